#!/usr/bin/env bash
# The table of docs/results/pomdp-files.md for tasks read from .POMDP files: for every file in DIR, the
# infinite-horizon bounds on the textbook model (the value the literature reports), their gap
# and solve time, and the episode reference pomdp(file=F,horizon=T): its method, value, bounds,
# Monte Carlo discounted return and solve time.
# Usage: scripts/pomdp_table.sh [DIR] [HORIZON] [EPISODES]   (defaults data/pomdp, 30, 20000)
set -euo pipefail
cd "$(dirname "$0")/.."
dir=${1:-data/pomdp}
horizon=${2:-30}
episodes=${3:-20000}
tmp=$(mktemp)
trap 'rm -f "$tmp"' EXIT
for f in "$dir"/*.POMDP; do
  ./build/metarl bayes --task "pomdp(file=$f,horizon=$horizon)" --episodes "$episodes" --json >>"$tmp"
done
python3 - "$tmp" <<'PY'
import json, os, re, sys
sys.path.insert(0, "scripts")
from json_stream import load_concatenated
reports = load_concatenated(sys.argv[1])
print("| file | infinite-horizon lower | upper | gap (relative) | solve s | T | reference method | value | bounds | MC discounted ± sem | solve s |")
print("|---|---|---|---|---|---|---|---|---|---|---|")
for r in reports:
    name = os.path.basename(re.search(r'file="([^"]+)"', r["task_id"]).group(1))
    by = {s["name"]: s for s in r["solvers"]}
    ref = by["finite_horizon"]
    inf = by.get("infinite_horizon_hsvi")
    cells = ["–"] * 4
    if inf:
        i = inf["info"]
        cells = [f"{i['lower_bound']:.5f}", f"{i['upper_bound']:.5f}", f"{i['gap']:.5f} ({i['relative_gap']:.1e})",
                 f"{inf['seconds']:.2f}"]
    ri = ref["info"]
    method = ri["method"] if "exact_infeasible" not in ri else f"hsvi (exact: {ri['exact_infeasible']})"
    print(f"| {name} | " + " | ".join(cells) + f" | {ri['horizon']} | {method} | {ref['value']:.5f} "
          f"| [{ri['lower_bound']:.5f}, {ri['upper_bound']:.5f}] | {ref['mc_discounted_mean']:.4f} ± {ref['mc_discounted_sem']:.4f} "
          f"| {ref['seconds']:.2f} |")
PY
