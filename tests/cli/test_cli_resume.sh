#!/usr/bin/env bash
# A real training process stopped by SIGTERM (as Slurm preempts) and then by SIGINT, resumed
# each time with `metarl train --resume`, ends with the metrics of an uninterrupted run,
# timing columns aside.
set -euo pipefail
bin=$1
src=$2
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
args=(--config "$src/configs/tiger_s08/rl2.json" --set train.updates=4000 --set train.log_interval=50
      --set agent.hidden_size=16 --set train.checkpoint_interval=0)

"$bin" train "${args[@]}" --out "$tmp/whole" >"$tmp/whole.out" 2>&1

# Waits until the run has written at least $2 metric rows (the header is line 1).
wait_rows() {
  for _ in $(seq 1 600); do
    [ -f "$1/metrics.csv" ] && [ "$(wc -l <"$1/metrics.csv")" -gt "$2" ] && return 0
    sleep 0.05
  done
  echo "run $1 wrote no metrics"; exit 1
}

stop_and_check() {  # $1 signal, $2 expected exit status; the run's pid is $pid
  wait_rows "$tmp/parts" "$3"
  kill "-$1" "$pid"
  status=0
  wait "$pid" || status=$?
  [ "$status" -eq "$2" ] || { echo "exit status $status after SIG$1, expected $2"; cat "$tmp/parts.out"; exit 1; }
  [ -f "$tmp/parts/checkpoints/resume.pt" ] || { echo "no resume.pt after SIG$1"; exit 1; }
  [ ! -f "$tmp/parts/checkpoints/final.pt" ] || { echo "final.pt after SIG$1: the run was not stopped"; exit 1; }
  grep -q "interrupted after update" "$tmp/parts/train.log" || { echo "train.log does not say it stopped"; exit 1; }
}

"$bin" train "${args[@]}" --out "$tmp/parts" >"$tmp/parts.out" 2>&1 &
pid=$!
stop_and_check TERM 143 3

"$bin" train --resume "$tmp/parts" >"$tmp/parts.out" 2>&1 &
pid=$!
stop_and_check INT 130 "$(( $(wc -l <"$tmp/parts/metrics.csv") + 2 ))"

"$bin" train --resume "$tmp/parts" >"$tmp/resume.out" 2>&1 || { cat "$tmp/resume.out"; exit 1; }
[ -f "$tmp/parts/checkpoints/final.pt" ] || { echo "the resumed run did not finish"; exit 1; }
[ "$(grep -c "resumed from" "$tmp/parts/train.log")" -eq 2 ] || { echo "train.log lacks two resumes"; exit 1; }

python3 "$src/tests/cli/same_metrics.py" "$tmp/whole/metrics.csv" "$tmp/parts/metrics.csv" 80

# provenance.json: the start and both resumes, each naming this binary (its --version).
python3 - "$tmp/parts/provenance.json" "$("$bin" --version)" <<'PY'
import json, sys
entries = json.load(open(sys.argv[1]))
assert len(entries) == 3, entries
assert all(e["build"] == sys.argv[2] for e in entries), (entries, sys.argv[2])
assert entries[0]["from_update"] == 0 and 0 < entries[1]["from_update"] < entries[2]["from_update"], entries
PY

# Resuming a finished run, or with --config, is refused with a message.
if "$bin" train --resume "$tmp/parts" >"$tmp/err.out" 2>&1; then echo "resumed a finished run"; exit 1; fi
grep -q "has finished" "$tmp/err.out" || { cat "$tmp/err.out"; exit 1; }
if "$bin" train --resume "$tmp/parts" --config "$src/configs/tiger_s08/rl2.json" >"$tmp/err.out" 2>&1; then
  echo "accepted --resume with --config"; exit 1
fi
echo "resume ok"
