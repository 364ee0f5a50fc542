#!/usr/bin/env bash
# train -> eval through the real binary, and the JSON shape of `metarl bayes --json`.
set -euo pipefail
bin=$1
src=$2
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT

"$bin" train --config "$src/configs/tiger_s08/rl2.json" --out "$tmp/run" --set train.updates=40 \
  --set train.log_interval=10 >"$tmp/train.out" 2>&1
for f in config.json metrics.csv train.log checkpoints/untrained.pt checkpoints/final.pt; do
  [ -f "$tmp/run/$f" ] || { echo "missing $f"; exit 1; }
done
head -1 "$tmp/run/metrics.csv" | grep -q "charts/episode_return" || { echo "metrics header"; exit 1; }
[ "$(wc -l <"$tmp/run/metrics.csv")" -eq 5 ] || { echo "expected 4 metric rows"; exit 1; }
grep -q '"updates": 40' "$tmp/run/config.json" || { echo "resolved config lacks the override"; exit 1; }
grep -q "BLAS" "$tmp/train.out" || { echo "no BLAS line at start-up"; exit 1; }

"$bin" eval --run "$tmp/run" --episodes 300 --json >"$tmp/eval.out"
# Another count than the config's eval.episodes (50,000): a file of its own, eval.json untouched.
[ ! -e "$tmp/run/eval.json" ] || { echo "eval --episodes 300 wrote eval.json"; exit 1; }
python3 - "$tmp/eval.out" "$tmp/run/eval_final_e300.json" <<'PY'
import json, sys
printed = json.load(open(sys.argv[1]))
saved = json.load(open(sys.argv[2]))
assert printed == saved, "printed and saved eval differ"
for k in ["task", "agent", "checkpoint", "episodes", "return_mean", "return_sem", "greedy_return_mean",
          "discounted_return_mean", "bayes_return", "bayes_value", "random_return", "normalized_score", "solved"]:
    assert k in saved, k
assert saved["episodes"] == 300 and saved["task"] == "tiger_s08"
PY

# Every predictive kind: its VAE metrics, and eval of its checkpoint.
for kind in predictive no_kl joint_rl; do
  "$bin" train --config "$src/configs/tiger_s08/$kind.json" --out "$tmp/$kind" --set train.updates=20 \
    --set train.log_interval=10 >"$tmp/$kind.out" 2>&1 || { cat "$tmp/$kind.out"; exit 1; }
  for col in losses/elbo losses/reward_nll losses/obs_nll losses/kl losses/policy; do
    head -1 "$tmp/$kind/metrics.csv" | grep -q "$col" || { echo "$kind: metrics lack $col"; exit 1; }
  done
  "$bin" eval --run "$tmp/$kind" --episodes 200 --json | python3 -c \
    "import json,sys; r=json.load(sys.stdin); assert r['agent'] == '$kind' and r['episodes'] == 200, r"
done
grep -q '"kl_coef": 0.0' "$tmp/no_kl/config.json" || { echo "no_kl's resolved config must show kl_coef 0"; exit 1; }

"$bin" bayes --task tiger_s08 --episodes 2000 --json >"$tmp/bayes.out"
python3 - "$tmp/bayes.out" <<'PY'
import json, sys
r = json.load(open(sys.argv[1]))
assert r["task"] == "tiger_s08" and r["episodes"] == 2000
assert r["solvers"][0]["name"] == "finite_horizon_alpha"
for s in r["solvers"]:
    for k in ["name", "value", "mc_discounted_mean", "mc_discounted_sem", "mc_return_mean", "mc_return_sem", "seconds"]:
        assert k in s, k
assert r["random_return_mean"] < -40
PY
"$bin" eval --agent bayes --task tiger_s08 --episodes 5000 --json | python3 -c \
  'import json,sys; r=json.load(sys.stdin); assert abs(r["normalized_score"]-1) < 3*r["normalized_score_sem"], r'
echo "train/eval/bayes CLI: 1 passed, 0 failed"
