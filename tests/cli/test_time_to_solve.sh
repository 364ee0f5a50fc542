#!/usr/bin/env bash
# scripts/time_to_solve.sh on a synthetic run whose answer is known: the mean of 5 log rows
# first reaches the threshold at update 700.
set -euo pipefail
src=$1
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
echo "$out" | grep -q "| tiger_s08 | rl2 | 1 | yes (≥ 2.9) | 600 | 6000 | 6.5 | 3.10 ± 0.07 | yes | 10.5 |" ||
  { echo "wrong first-hold row"; exit 1; }
rm "$run/eval.json"
if bash "$src/scripts/time_to_solve.sh" "$run" >/dev/null 2>&1; then echo "missing eval.json must fail"; exit 1; fi
echo "time_to_solve: ok"
