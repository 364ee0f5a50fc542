#!/usr/bin/env bash
# Regenerates the Bayes-optimal table of docs/results/bayes-optimal.md: for every variant, each solver's
# discounted value, Monte Carlo discounted and episode return ± sem, grid/settings and
# solve time, beside the random policy and the simple baseline (method §1.8).
# Usage: scripts/bayes_table.sh [EPISODES]   (default 50,000; 10,000 for T > 100)
set -euo pipefail
cd "$(dirname "$0")/.."
episodes=${1:-50000}
tmp=$(mktemp)
trap 'rm -f "$tmp"' EXIT
for v in $(./build/metarl tasks --variants); do
  n=$episodes
  case $v in dynbandit_*|cart) [ "$episodes" -gt 10000 ] && n=10000 ;; esac
  ./build/metarl bayes --task "$v" --episodes "$n" --json >>"$tmp"
done
python3 - "$tmp" <<'PY'
import json, sys
sys.path.insert(0, "scripts")
from json_stream import load_concatenated
reports = load_concatenated(sys.argv[1])
print("| variant | policy | value (discounted) | MC discounted ± sem | MC episode return ± sem | solve s | settings |")
print("|---|---|---|---|---|---|---|")
total = 0.0
for r in reports:
    for s in r["solvers"]:
        total += s["seconds"]
        info = ", ".join(f"{k}={v}" for k, v in s["info"].items() if k != "residual")
        print(f"| {r['task']} | {s['name']} | {s['value']:.4f} | {s['mc_discounted_mean']:.3f} ± {s['mc_discounted_sem']:.3f} "
              f"| {s['mc_return_mean']:.3f} ± {s['mc_return_sem']:.3f} | {s['seconds']:.3f} | {info} |")
    if "baseline" in r:
        b = r["baseline"]
        print(f"| {r['task']} | {b['name']} | – | {b['mc_discounted_mean']:.3f} ± {b['mc_discounted_sem']:.3f} "
              f"| {b['mc_return_mean']:.3f} ± {b['mc_return_sem']:.3f} | – | – |")
    print(f"| {r['task']} | random | – | {r['random_discounted_mean']:.3f} ± {r['random_discounted_sem']:.3f} "
          f"| {r['random_return_mean']:.3f} ± {r['random_return_sem']:.3f} | – | {r['episodes']} episodes |")
print(f"\nAll solvers of all {len(reports)} variants: {total:.2f} s of solve time in total (one core).")
PY
