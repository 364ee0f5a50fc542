#!/usr/bin/env bash
# A task without a Bayes-optimal solver (the template task `coin`, docs/adding-a-task.md):
# train, eval, analyse and bayes do what they can and say what they skip.
set -euo pipefail
bin=$1
src=$2
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
export OPENBLAS_NUM_THREADS=1

"$bin" train --config "$src/configs/tiger_s08/rl2.json" --set task=coin --set train.updates=40 \
  --out "$tmp/run" >"$tmp/train.out" 2>&1 || { cat "$tmp/train.out"; exit 1; }
"$bin" eval --run "$tmp/run" --episodes 500 --json >"$tmp/eval.json"
python3 - "$tmp/eval.json" <<'PY'
import json, sys
r = json.load(open(sys.argv[1]))
assert r["bayes_return"] is None and r["normalized_score"] is None and r["gap_to_bayes"] is None, r
assert r["bayes_skipped"] == "the task has no Bayes-optimal solver", r
assert isinstance(r["return_mean"], float) and isinstance(r["random_return"], float), r
PY
"$bin" eval --run "$tmp/run" --episodes 500 | grep -q "Bayes-optimal *skipped: the task has no Bayes-optimal solver"
"$bin" analyse --run "$tmp/run" >"$tmp/analyse.out" 2>&1 || { cat "$tmp/analyse.out"; exit 1; }
grep -q "analysis skipped: .*has no Bayes-optimal solver" "$tmp/analyse.out"
[ ! -e "$tmp/run/analysis/sms.json" ] || { echo "a skipped analysis wrote sms.json"; exit 1; }
"$bin" bayes --task coin --episodes 500 | grep -q "no Bayes-optimal solver for this task"
if "$bin" eval --agent bayes --task coin >"$tmp/bayes_agent.out" 2>&1; then
  echo "eval --agent bayes on a task without a solver must fail"; exit 1
fi
grep -q "has no Bayes-optimal solver" "$tmp/bayes_agent.out"
