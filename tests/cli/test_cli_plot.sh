#!/usr/bin/env bash
# `metarl plot`: one run's learning curves into RUN/plots, two runs on shared charts into
# --out, PNG beside the SVG where rsvg-convert is installed, and clear errors.
set -euo pipefail
bin=$1
src=$2
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
export OPENBLAS_NUM_THREADS=1

for seed in 1 2; do
  "$bin" train --config "$src/configs/tiger_s08/rl2.json" --out "$tmp/s$seed" --set seed=$seed \
    --set train.updates=40 --set train.log_interval=10 >/dev/null 2>&1
done
"$bin" eval --run "$tmp/s1" --episodes 200 >/dev/null 2>&1
"$bin" plot --run "$tmp/s1" >"$tmp/plot.out"
grep -q "wrote $tmp/s1/plots/charts_episode_return.svg" "$tmp/plot.out"
for f in charts_episode_return charts_discounted_return losses_entropy losses_value; do
  [ -s "$tmp/s1/plots/$f.svg" ] || { echo "missing $f.svg"; exit 1; }
  if command -v rsvg-convert >/dev/null; then [ -s "$tmp/s1/plots/$f.png" ] || { echo "missing $f.png"; exit 1; }; fi
done
grep -q "Bayes-optimal" "$tmp/s1/plots/charts_episode_return.svg"
if grep -q "e+0" "$tmp/s1/plots/charts_episode_return.svg"; then echo "a tick in exponent notation"; exit 1; fi

"$bin" plot --run "$tmp/s1" --run "$tmp/s2" --out "$tmp/both" >/dev/null
grep -q ">s1</text>" "$tmp/both/charts_episode_return.svg"
grep -q ">s2</text>" "$tmp/both/charts_episode_return.svg"
# One task, and s2 without an eval.json: the lines come from the task's solver all the same.
grep -q "Bayes-optimal" "$tmp/both/charts_episode_return.svg" || { echo "no reference lines for one task"; exit 1; }
# Each run keeps its colour across the charts (the stroke of its curve).
colour() { grep -o '<polyline fill="none" stroke="#[0-9a-f]*"' "$1" | sed -n "$2p"; }
[ "$(colour "$tmp/both/charts_episode_return.svg" 2)" = "$(colour "$tmp/both/losses_entropy.svg" 2)" ] ||
  { echo "s2 changed colour between charts"; exit 1; }
# Runs of two tasks: no reference line, and a word saying why.
"$bin" train --config "$src/configs/bandit/rl2.json" --out "$tmp/b1" --set train.updates=20 --set train.log_interval=10 \
  >/dev/null 2>&1
"$bin" plot --run "$tmp/s1" --run "$tmp/b1" --out "$tmp/mixed" >"$tmp/mixed.out" 2>&1
grep -q "trained on different tasks" "$tmp/mixed.out" || { cat "$tmp/mixed.out"; exit 1; }
if grep -q "Bayes-optimal" "$tmp/mixed/charts_episode_return.svg"; then echo "a reference line for two tasks"; exit 1; fi

if "$bin" plot --run "$tmp/nothing" >"$tmp/err.out" 2>&1; then echo "plot of a missing run must fail"; exit 1; fi
grep -q "has no metrics.csv (not a metarl run)" "$tmp/err.out"
