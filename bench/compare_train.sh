#!/usr/bin/env bash
# Training throughput of two metarl builds, same machine, same run, one thread: each case
# trains with the old and the new binary in turn (REPEATS pairs, so a slow spell of a shared
# machine hits both), from the same config; the medians and the new/old ratio are printed.
# Timing is the trainer's own (metrics.csv wall_s of the last row: training only, no startup).
#   bash bench/compare_train.sh OLD_METARL NEW_METARL [REPEATS] [SCALE]
# SCALE multiplies every case's update count (default 1); ONLY=REGEX keeps the cases whose
# label matches.
set -euo pipefail
old=${1:?old metarl binary}
new=${2:?new metarl binary}
repeats=${3:-3}
scale=${4:-1}
root=$(cd "$(dirname "$0")/.." && pwd)
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
export OPENBLAS_NUM_THREADS=1 OMP_NUM_THREADS=1

# label | config | --set overrides | updates
cases=(
  "rl2 tiger_s08 256|configs/tiger_s08/rl2.json|agent.hidden_size=256|2000"
  "rl2 tiger_s08 64|configs/tiger_s08/rl2.json|agent.hidden_size=64|4000"
  "paper oracle rl2|configs/paper/oracle/rl2.json||3000"
  "paper oracle predictive|configs/paper/oracle/predictive.json||3000"
  "predictive gru tiger_s08 256|configs/tiger_s08/predictive.json|agent.hidden_size=256|800"
  "predictive gru tiger_s08 64|configs/tiger_s08/predictive.json|agent.hidden_size=64|3000"
  "predictive gru oracle 64|configs/oracle/predictive.json||3000"
)

# Prints "updates/s env_steps/s" of one training run.
run_one() {
  local bin=$1 config=$2 sets=$3 updates=$4 out="$tmp/run"
  rm -rf "$out"
  local args=(train --config "$root/$config" --set "train.updates=$updates" --set "train.log_interval=$updates"
              --set train.checkpoint_interval=0 --set threads=1 --out "$out")
  for s in $sets; do args+=(--set "$s"); done
  "$bin" "${args[@]}" > /dev/null 2>&1
  python3 - "$out/metrics.csv" <<'PY'
import csv, sys
row = list(csv.DictReader(open(sys.argv[1])))[-1]
w = float(row["wall_s"])
print(float(row["update"]) / w, float(row["env_steps"]) / w)
PY
}

median() { sort -g | awk '{a[NR]=$1} END {print (NR % 2) ? a[(NR+1)/2] : (a[NR/2] + a[NR/2+1]) / 2}'; }

printf "old: %s\nnew: %s\n%d alternating pairs per case, medians\n\n" "$old" "$new" "$repeats"
printf "%-30s %12s %12s %14s %14s %8s %8s\n" case "old upd/s" "new upd/s" "old steps/s" "new steps/s" "upd x" "steps x"
for c in "${cases[@]}"; do
  IFS='|' read -r label config sets updates <<< "$c"
  if [ -n "${ONLY:-}" ] && ! [[ $label =~ $ONLY ]]; then continue; fi
  updates=$(( updates * scale ))
  : > "$tmp/ou"; : > "$tmp/nu"; : > "$tmp/os"; : > "$tmp/ns"; : > "$tmp/ru"; : > "$tmp/rs"
  for _ in $(seq "$repeats"); do
    read -r ou os < <(run_one "$old" "$config" "$sets" "$updates")
    read -r nu ns < <(run_one "$new" "$config" "$sets" "$updates")
    echo "$ou" >> "$tmp/ou"; echo "$nu" >> "$tmp/nu"; echo "$os" >> "$tmp/os"; echo "$ns" >> "$tmp/ns"
    echo "$nu $ou" | awk '{print $1 / $2}' >> "$tmp/ru"
    echo "$ns $os" | awk '{print $1 / $2}' >> "$tmp/rs"
  done
  printf "%-30s %12.1f %12.1f %14.0f %14.0f %7.2fx %7.2fx\n" "$label" "$(median < "$tmp/ou")" "$(median < "$tmp/nu")" \
    "$(median < "$tmp/os")" "$(median < "$tmp/ns")" "$(median < "$tmp/ru")" "$(median < "$tmp/rs")"
done
