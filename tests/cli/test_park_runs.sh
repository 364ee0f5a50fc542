#!/usr/bin/env bash
# scripts/park_runs.sh: a sweep's run stopped mid-training (a predictive run with a replay
# buffer, whose resume.pt alone holds the buffer) is parked, unparked into another sweep
# directory as on a new machine, resumed there and ends with the metrics of an uninterrupted
# run, timing columns aside; parking a finished sweep removes the archive; unparking never
# overwrites a run that has files of its own; bad arguments exit 2 with a message.
set -euo pipefail
bin=$1
src=$(cd "$2" && pwd)
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
park=$src/scripts/park_runs.sh
cat >"$tmp/spec.json" <<JSON
{"name": "park", "config": "$src/configs/tiger_s08/predictive.json", "axes": {"seed": [1]},
 "set": {"train.updates": 3000, "train.log_interval": 50, "train.checkpoint_interval": 500,
         "agent.hidden_size": 16, "vae.buffer_episodes": 300, "vae.batch_episodes": 8},
 "eval": {"episodes": 200}}
JSON
run_sweep() { "$bin" sweep --spec "$tmp/spec.json" --out "$1" --jobs 1 >"$1.out" 2>&1; }

run_sweep "$tmp/whole" || { cat "$tmp/whole.out"; exit 1; }

# Started directly, not through run_sweep: SIGINT must reach metarl, not a subshell.
"$bin" sweep --spec "$tmp/spec.json" --out "$tmp/here" --jobs 1 >"$tmp/here.out" 2>&1 &
pid=$!
for _ in $(seq 1 1200); do
  [ -f "$tmp/here/runs/seed1/checkpoints/update_500.pt" ] && break
  sleep 0.05
done
kill -INT "$pid"
status=0
wait "$pid" || status=$?
[ "$status" -eq 130 ] || { echo "sweep exit status $status after SIGINT"; cat "$tmp/here.out"; exit 1; }

bash "$park" park "$tmp/spec.json" "$tmp/here" "$tmp/parked" --bin "$bin" >"$tmp/park.out" 2>&1 || {
  cat "$tmp/park.out"; exit 1; }
grep -q "^parked seed1 from resume.pt" "$tmp/park.out" || { cat "$tmp/park.out"; exit 1; }
contents=$(xz -dc "$tmp/parked/seed1.tar.xz" | tar -tf - | sort | tr '\n' ' ')
for f in config.json metrics.csv provenance.json checkpoints/untrained.pt checkpoints/resume.pt; do
  grep -q " $f \|^$f " <<<"$contents" || { echo "archive lacks $f: $contents"; exit 1; }
done
if grep -q "update_\|lock-holder" <<<"$contents"; then echo "archive holds more than it needs: $contents"; exit 1; fi

# On "another machine": only the archive and the sweep file.
bash "$park" unpark "$tmp/parked" "$tmp/there" >"$tmp/unpark.out" 2>&1 || { cat "$tmp/unpark.out"; exit 1; }
grep -q "unparked 1 run(s)" "$tmp/unpark.out" || { cat "$tmp/unpark.out"; exit 1; }
run_sweep "$tmp/there" || { cat "$tmp/there.out"; exit 1; }
grep -q "1 finished" "$tmp/there.out" || { cat "$tmp/there.out"; exit 1; }
grep -q "resumed from" "$tmp/there/runs/seed1/train.log" || { echo "the unparked run did not resume"; exit 1; }
python3 "$src/tests/cli/same_metrics.py" "$tmp/whole/runs/seed1/metrics.csv" "$tmp/there/runs/seed1/metrics.csv" 60

# Done: parking again removes its archive. Unparking never replaces a run's own files.
bash "$park" unpark "$tmp/parked" "$tmp/there" >"$tmp/again.out" 2>&1
grep -q "skip seed1: .* holds files of its own" "$tmp/again.out" || { cat "$tmp/again.out"; exit 1; }
bash "$park" park "$tmp/spec.json" "$tmp/there" "$tmp/parked" --bin "$bin" >"$tmp/done.out" 2>&1
grep -q "removed seed1.tar.xz: the run is done" "$tmp/done.out" || { cat "$tmp/done.out"; exit 1; }
[ ! -e "$tmp/parked/seed1.tar.xz" ] || { echo "the finished run's archive stayed"; exit 1; }

status=0
bash "$park" park "$tmp/spec.json" "$tmp/nowhere" "$tmp/p2" --bin "$bin" >"$tmp/bad.out" 2>&1 || status=$?
[ "$status" -eq 2 ] && grep -q "holds no sweep" "$tmp/bad.out" || { echo "status $status"; cat "$tmp/bad.out"; exit 1; }
status=0
bash "$park" shelve >"$tmp/bad.out" 2>&1 || status=$?
[ "$status" -eq 2 ] && grep -q "park_runs.sh park" "$tmp/bad.out" || { echo "status $status"; cat "$tmp/bad.out"; exit 1; }
echo "park ok"
