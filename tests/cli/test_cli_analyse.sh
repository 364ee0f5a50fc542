#!/usr/bin/env bash
# `metarl analyse` through the real binary: sms.json's shape, the pictures, merging of
# checkpoints analysed separately, and its error cases.
set -euo pipefail
bin=$1
src=$2
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT

"$bin" train --config "$src/configs/tiger_s08/rl2.json" --out "$tmp/run" --set train.updates=30 \
  --set train.log_interval=10 >"$tmp/train.out" 2>&1 || { cat "$tmp/train.out"; exit 1; }
small=(--set analysis.train_episodes=40 --set analysis.test_episodes=30 --set analysis.max_epochs=15
       --set analysis.picture_points=50)
"$bin" analyse --run "$tmp/run" "${small[@]}" >"$tmp/analyse.out" 2>"$tmp/analyse.err" ||
  { cat "$tmp/analyse.err"; exit 1; }
grep -q "meta_to_bayes" "$tmp/analyse.out" || { echo "no summary printed"; cat "$tmp/analyse.out"; exit 1; }
grep -q "units of 1e-2" "$tmp/analyse.out" || { echo "the summary must say its units"; exit 1; }
grep -q "wrote $tmp/run/analysis/sms.json" "$tmp/analyse.err" || { echo "sms.json not listed"; exit 1; }
grep -q "wrote $tmp/run/analysis/state_space_final_bottleneck.svg" "$tmp/analyse.err" ||
  { echo "the pictures are not listed"; cat "$tmp/analyse.err"; exit 1; }
python3 - "$tmp/run" <<'PY'
import json, os, re, sys
run = sys.argv[1]
sms = json.load(open(os.path.join(run, "analysis", "sms.json")))
assert sms["format_version"] == 1 and sms["agent"] == "rl2", sms.keys()
assert sms["samples"]["train_episodes"] == 40 and sms["samples"]["test_episodes"] == 30
assert sms["settings"]["max_epochs"] == 15 and sms["settings"]["seed"] == 1
for ckpt in ["untrained", "final"]:
    for layer in ["bottleneck", "recurrent"]:
        for direction in ["meta_to_bayes", "bayes_to_meta"]:
            r = sms["checkpoints"][ckpt][layer][direction]
            for k in ["D_s", "D_s_raw", "D_o", "disagreement"]:
                assert isinstance(r[k], (int, float)), (ckpt, layer, direction, k, r[k])
            assert 0 <= r["disagreement"] <= 1 and r["D_o"] >= 0 and r["D_s"] >= 0
    assert sms["checkpoint_info"][ckpt]["update"] == (0 if ckpt == "untrained" else 30)
points = min(50, sms["samples"]["test_steps"])
for name, rel in sms["pictures"].items():
    svg = open(os.path.join(run, rel)).read()
    assert svg.startswith("<?xml") and svg.rstrip().endswith("</svg>"), name
    group = svg[svg.index('<g id="points"'):svg.index("</g>", svg.index('<g id="points"'))]
    assert group.count("<circle") == points, (name, group.count("<circle"), points)
    assert '<polyline id="trajectory"' in svg, name
assert set(sms["pictures"]) == {"bayes", "untrained/bottleneck", "untrained/recurrent", "final/bottleneck",
                                "final/recurrent"}, sms["pictures"].keys()
PY

# Analysing one checkpoint again keeps the other's results (same settings).
cp "$tmp/run/analysis/sms.json" "$tmp/before.json"
"$bin" analyse --run "$tmp/run" --checkpoint final "${small[@]}" --json >"$tmp/final.json" 2>/dev/null
python3 - "$tmp/before.json" "$tmp/final.json" "$tmp/run/analysis/sms.json" <<'PY'
import json, sys
before, printed, saved = (json.load(open(p)) for p in sys.argv[1:])
assert printed["checkpoints"] == saved["checkpoints"]
assert saved["checkpoints"]["untrained"] == before["checkpoints"]["untrained"]
# Same seed and settings: the same numbers.
assert saved["checkpoints"]["final"] == before["checkpoints"]["final"], "analysis is not reproducible"
PY

# One worker or two: the same numbers.
"$bin" analyse --run "$tmp/run" --checkpoint final "${small[@]}" --set analysis.workers=1 --json >"$tmp/one.json" \
  2>/dev/null
python3 - "$tmp/final.json" "$tmp/one.json" <<'PY'
import json, sys
a, b = (json.load(open(p)) for p in sys.argv[1:])
assert a["checkpoints"]["final"] == b["checkpoints"]["final"], "results depend on analysis.workers"
PY

expect_error() {  # expect_error "what the message must contain" args...
  local want=$1
  shift
  set +e
  "$bin" analyse "$@" >"$tmp/err.out" 2>&1
  local code=$?
  set -e
  [ "$code" -eq 2 ] || { echo "expected exit 2, got $code: $*"; cat "$tmp/err.out"; exit 1; }
  grep -q -- "$want" "$tmp/err.out" || { echo "message lacks '$want': $*"; cat "$tmp/err.out"; exit 1; }
}
expect_error "no config.json" --run "$tmp/nowhere"
expect_error "only analysis.\* keys" --run "$tmp/run" --set train.updates=5
expect_error "analysis.mapper_hidden" --run "$tmp/run" --set analysis.mapper_hidden=64,x
expect_error "analysis.test_episodes" --run "$tmp/run" --set analysis.test_episodes=0
expect_error "analysis.bogus" --run "$tmp/run" --set analysis.bogus=1
echo "not a checkpoint" >"$tmp/bad.pt"
expect_error "bad.pt" --run "$tmp/run" --checkpoint "$tmp/bad.pt" "${small[@]}"
# A failed analysis leaves the earlier results whole.
python3 -c "import json,sys; json.load(open(sys.argv[1]))" "$tmp/run/analysis/sms.json"
echo "analyse: ok"
