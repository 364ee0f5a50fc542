#!/usr/bin/env bash
# scripts/time_to_solve.sh on a synthetic run whose answer is known: the mean of 5 log rows
# first reaches the threshold at update 600; then --eval-checkpoints on a small real run.
set -euo pipefail
src=$1
bin=$2
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
run="$tmp/tiger_s08-rl2-seed1"
mkdir -p "$run"
echo '{"seed": 1, "agent": {"kind": "rl2"}}' >"$run/config.json"
echo '{"task": "tiger_s08", "solved_threshold": 2.9, "solved": true, "return_mean": 3.1, "return_sem": 0.07}' \
  >"$run/eval.json"
{
  echo "update,env_steps,wall_s,charts/episode_return"
  # returns per row: 0 0 0 5 5 5 ...; rows 1-5 average 2.0, rows 2-6 average 3.0
  i=0
  for r in 0 0 0 5 5 5 5 5 5 5; do
    i=$((i + 100))
    echo "$i,$((i * 10)),$((i / 100)).5,$r"
  done
} >"$run/metrics.csv"
out=$(bash "$src/scripts/time_to_solve.sh" "$run")
echo "$out"
# Rows (1-based) 2-6 hold 0,0,5,5,5: mean 3.0 >= 2.9 first at row 6 = update 600.
echo "$out" | grep -q "| tiger_s08 | rl2 | 1 | yes (≥ 2.9) | 600 | 6000 | 6.5 | not evaluated | – | – | – | 3.10 ± 0.07 | yes | 10.5 |" ||
  { echo "wrong first-hold row"; exit 1; }
# --of-bayes 0.9 with a Bayes return of 5: threshold 4.5, first held by rows 4-8 (mean 5.0) = update 800.
sed -i 's/"return_sem": 0.07}/"return_sem": 0.07, "bayes_return": 5.0}/' "$run/eval.json"
out=$(bash "$src/scripts/time_to_solve.sh" --of-bayes 0.9 "$run")
echo "$out" | grep -q "| tiger_s08 | rl2 | 1 | yes (≥ 4.5) | 800 | 8000 | 8.5 |" || { echo "wrong --of-bayes row: $out"; exit 1; }
# Evaluated checkpoints: 300 and 900 solved, 200 not; the first solved is 300 (numeric order,
# not the file names' order).
for u in 200 300 900; do echo "{\"solved\": $([ $u = 200 ] && echo false || echo true)}" >"$run/eval_update_$u.json"; done
out=$(bash "$src/scripts/time_to_solve.sh" "$run")
echo "$out" | grep -q "| 600 | 6000 | 6.5 | yes (3 evaluated) | 300 | 3000 | 3.5 | 3.10" ||
  { echo "wrong first solved checkpoint: $out"; exit 1; }
rm "$run/eval.json"
if bash "$src/scripts/time_to_solve.sh" "$run" >/dev/null 2>&1; then echo "missing eval.json must fail"; exit 1; fi
# A real run: --eval-checkpoints evaluates each intermediate checkpoint once.
real="$tmp/real"
"$bin" train --config "$src/configs/tiger_s08/rl2.json" --set train.updates=200 --set train.log_interval=50 \
  --set train.checkpoint_interval=100 --set eval.episodes=300 --out "$real" >/dev/null 2>&1
"$bin" eval --run "$real" >/dev/null
out=$(METARL="$bin" bash "$src/scripts/time_to_solve.sh" --eval-checkpoints "$real")
echo "$out"
[ -f "$real/eval_update_100.json" ] || { echo "update_100.pt was not evaluated"; exit 1; }
echo "$out" | grep -Eq "\| (none of 1|yes \(1 evaluated\)) \|" || { echo "wrong checkpoint column"; exit 1; }
stamp=$(stat -c %Y "$real/eval_update_100.json")
sleep 1
METARL="$bin" bash "$src/scripts/time_to_solve.sh" --eval-checkpoints "$real" >/dev/null
[ "$(stat -c %Y "$real/eval_update_100.json")" = "$stamp" ] || { echo "an evaluated checkpoint was evaluated again"; exit 1; }
echo "time_to_solve: ok"
