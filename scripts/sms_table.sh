#!/usr/bin/env bash
# Runs `metarl analyse` (defaults: untrained and final checkpoints) on the given run
# directories, one after another (each uses both cores), and prints the paper-style SMS
# table (method §4.6 layout, units of 1e-2) for the pages of docs/results/: one column per run and
# layer, rows D_o and D_s in both directions, trained and untrained; then each analysis's
# wall time. Runs already analysed with the same settings are analysed again (cheap).
# Usage: scripts/sms_table.sh RUN_DIR ...
set -euo pipefail
cd "$(dirname "$0")/.."
[ $# -gt 0 ] || { echo "usage: scripts/sms_table.sh RUN_DIR ..."; exit 2; }
times=()
for run in "$@"; do
  start=$(date +%s.%N)
  ./build/metarl analyse --run "$run" >/dev/null 2>"$run/analysis.log" || { cat "$run/analysis.log"; exit 1; }
  times+=("$(python3 -c "import sys; print(f'{float(sys.argv[2]) - float(sys.argv[1]):.1f}')" "$start" "$(date +%s.%N)")")
done
python3 - "$@" <<'PY'
import json, os, sys
runs = sys.argv[1:]
sms = [json.load(open(os.path.join(r, "analysis", "sms.json"))) for r in runs]
cols = [(i, layer) for layer in ("bottleneck", "recurrent") for i in range(len(runs))]
head = " | ".join(f"{sms[i]['agent']} {layer}" for i, layer in cols)
rows = [("D_o", "meta_to_bayes", "D_o M→B"), ("D_s", "meta_to_bayes", "D_s M→B"),
        ("D_o", "bayes_to_meta", "D_o B→M"), ("D_s", "bayes_to_meta", "D_s B→M"),
        ("D_s_belief", "meta_to_bayes", "D_s M→B, belief only")]
for ckpt in ("final", "untrained"):
    print(f"\n{sms[0]['task']}, checkpoint `{ckpt}` (units 1e-2)\n")
    print(f"| | {head} |")
    print("|---" * (len(cols) + 1) + "|")
    for key, direction, label in rows:
        cells = []
        for i, layer in cols:
            v = sms[i]["checkpoints"][ckpt][layer][direction].get(key)
            cells.append("–" if v is None else f"{100 * v:.2f}")
        print(f"| {label} | " + " | ".join(cells) + " |")
PY
echo
for i in "${!times[@]}"; do echo "analysis wall time ${times[$i]} s: ${*:$((i + 1)):1}"; done
