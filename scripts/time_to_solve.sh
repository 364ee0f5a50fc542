#!/usr/bin/env bash
# Time to solve (SPEC §1.8) from training runs: for each run directory, the first logging
# row at which the mean training return (sampled policy, like the threshold) over the last
# WINDOW rows (default 5) reaches the variant's solved threshold; its update, env steps and
# wall time; and the run's final evaluation (eval.json). One Markdown row per run.
# Usage: scripts/time_to_solve.sh [--window N] RUN_DIR ...   (runs from scripts/train_table.sh)
set -euo pipefail
window=5
if [ "${1:-}" = "--window" ]; then window=$2; shift 2; fi
[ $# -gt 0 ] || { echo "usage: scripts/time_to_solve.sh [--window N] RUN_DIR ..."; exit 2; }
python3 - "$window" "$@" <<'PY'
import csv, json, os, sys
window = int(sys.argv[1])
print(f"| variant | agent | seed | first holds ≥ threshold (mean of {window} log rows) | update | env steps | wall s "
      "| final eval return | solved at the end | total train s |")
print("|---|---|---|---|---|---|---|---|---|---|")
for run in sys.argv[2:]:
    for f in ("config.json", "metrics.csv", "eval.json"):
        if not os.path.exists(os.path.join(run, f)):
            sys.exit(f"time_to_solve: {run}: no {f} (train it, then `metarl eval --run {run}`)")
    cfg = json.load(open(os.path.join(run, "config.json")))
    ev = json.load(open(os.path.join(run, "eval.json")))
    thr = ev.get("solved_threshold")
    rows = list(csv.DictReader(open(os.path.join(run, "metrics.csv"))))
    hit = None
    if thr is not None:
        for i in range(window - 1, len(rows)):
            mean = sum(float(r["charts/episode_return"]) for r in rows[i - window + 1:i + 1]) / window
            if mean >= thr:
                hit = rows[i]
                break
    where = ("never" if hit is None else "yes") if thr is not None else "no threshold"
    cells = [ev["task"], cfg["agent"]["kind"], str(cfg["seed"]), f"{where} (≥ {thr})",
             hit["update"] if hit else "–", hit["env_steps"] if hit else "–",
             f"{float(hit['wall_s']):.1f}" if hit else "–",
             f"{ev['return_mean']:.2f} ± {ev['return_sem']:.2f}", "yes" if ev.get("solved") else "no",
             f"{float(rows[-1]['wall_s']):.1f}"]
    print("| " + " | ".join(cells) + " |")
PY
