#!/usr/bin/env bash
# Trains an agent kind with its default config (configs/<variant>/<kind>.json) on the given
# variants and seeds (two runs at a time, one per core), evaluates each (the config's
# eval.episodes), and prints one Markdown row per run for the pages of docs/results/. Finished runs
# are not retrained.
# Usage: scripts/train_table.sh OUT_DIR KIND "VARIANT ..." [SEED ...]
#   e.g. scripts/train_table.sh runs/tiger_table rl2 "tiger_s08 tiger_s07 tiger_d08 tiger_d07" 1 2 3
set -euo pipefail
cd "$(dirname "$0")/.."
usage='usage: scripts/train_table.sh OUT_DIR KIND "VARIANT ..." [SEED ...]'
out=${1:?$usage}
kind=${2:?$usage}
read -r -a variants <<<"${3:?$usage}"
shift 3
seeds=("$@")
[ ${#seeds[@]} -gt 0 ] || seeds=(1 2 3)
jobs=()
for seed in "${seeds[@]}"; do
  for v in "${variants[@]}"; do
    jobs+=("$v:$seed")
  done
done
run_one() {
  local v=${1%%:*} seed=${1##*:}
  local dir="$out/$v-$kind-seed$seed"
  [ -f "$dir/eval.json" ] && return 0
  rm -rf "$dir"
  ./build/metarl train --config "configs/$v/$kind.json" --set seed="$seed" --out "$dir" >"$dir.train.out" 2>&1
  ./build/metarl eval --run "$dir" --json >"$dir.eval.out" 2>&1
}
export -f run_one
export out kind
mkdir -p "$out"
printf '%s\n' "${jobs[@]}" | xargs -P 2 -I{} bash -c 'run_one {}'
echo "| variant | agent | seed | train wall s | env steps | return (sampled) | greedy | Bayes return | normalized | solved |"
echo "|---|---|---|---|---|---|---|---|---|---|"
for j in "${jobs[@]}"; do
  v=${j%%:*}; seed=${j##*:}; dir="$out/$v-$kind-seed$seed"
  python3 - "$dir" "$v" "$kind" "$seed" <<'PY'
import json, sys, csv
d, v, kind, seed = sys.argv[1:]
e = json.load(open(d + "/eval.json"))
rows = list(csv.DictReader(open(d + "/metrics.csv")))
last = rows[-1]
print(f"| {v} | {kind} | {seed} | {float(last['wall_s']):.0f} | {int(float(last['env_steps']))} | "
      f"{e['return_mean']:.2f} ± {e['return_sem']:.2f} | {e['greedy_return_mean']:.2f} | "
      f"{e['bayes_return']:.2f} ± {e['bayes_return_sem']:.2f} | {e['normalized_score']:.4f} | "
      f"{'yes' if e['solved'] else 'no'} (≥ {e['solved_threshold']}) |")
PY
done
