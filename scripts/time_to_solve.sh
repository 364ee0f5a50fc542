#!/usr/bin/env bash
# Time to solve (method §1.8) from training runs: for each run directory, the first logging
# row at which the mean training return (sampled policy, like the threshold) over the last
# WINDOW rows (default 5) reaches the variant's solved threshold; its update, env steps and
# wall time; the first intermediate checkpoint whose evaluation (eval_update_<N>.json, the
# run's eval.episodes of the sampled policy, as method §1.8 asks) is solved; and the run's final
# evaluation (eval.json). One Markdown row per run. With --eval-checkpoints, checkpoints
# without an evaluation are evaluated first (`metarl eval --checkpoint`; $METARL or
# build/metarl; their logs go to RUN/eval_checkpoints.log); without it, only existing
# evaluations are read. With --of-bayes F the threshold is F times the Bayes-optimal return of
# the same evaluation instead (the oracle transfer's "90% of the Bayes return": --of-bayes 0.9;
# only for tasks whose Bayes return is positive).
# Usage: scripts/time_to_solve.sh [--window N] [--of-bayes F] [--eval-checkpoints] RUN_DIR ...
#   (runs from scripts/train_table.sh)
set -euo pipefail
window=5
of_bayes=0
eval_checkpoints=0
while [ $# -gt 0 ]; do
  case $1 in
    --window) window=$2; shift 2 ;;
    --of-bayes) of_bayes=$2; shift 2 ;;
    --eval-checkpoints) eval_checkpoints=1; shift ;;
    *) break ;;
  esac
done
[ $# -gt 0 ] || { echo "usage: scripts/time_to_solve.sh [--window N] [--of-bayes F] [--eval-checkpoints] RUN_DIR ..."; exit 2; }
metarl=${METARL:-$(dirname "$0")/../build/metarl}
if [ $eval_checkpoints = 1 ]; then
  for run in "$@"; do
    for ckpt in "$run"/checkpoints/update_*.pt; do
      [ -e "$ckpt" ] || continue
      name=$(basename "$ckpt" .pt)
      [ -f "$run/eval_$name.json" ] || "$metarl" eval --run "$run" --checkpoint "$ckpt" >/dev/null 2>>"$run/eval_checkpoints.log"
    done
  done
fi
python3 - "$window" "$of_bayes" "$@" <<'PY'
import csv, glob, json, os, re, sys
window = int(sys.argv[1])
of_bayes = float(sys.argv[2])


def threshold_of(ev, run):
    """The variant's solved threshold, or of_bayes x the evaluation's Bayes return."""
    if of_bayes <= 0:
        return ev.get("solved_threshold")
    bayes = ev.get("bayes_return")
    if bayes is None or bayes <= 0:
        sys.exit(f"time_to_solve: {run}: --of-bayes needs a positive Bayes return (eval.json has {bayes})")
    return of_bayes * bayes


def reaches(ev, run):
    return ev.get("solved") if of_bayes <= 0 else ev["return_mean"] >= threshold_of(ev, run)
print(f"| variant | agent | seed | first holds ≥ threshold (mean of {window} log rows) | update | env steps | wall s "
      "| first solved checkpoint (eval) | update | env steps | wall s "
      "| final eval return | solved at the end | total train s |")
print("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|")
for run in sys.argv[3:]:
    for f in ("config.json", "metrics.csv", "eval.json"):
        if not os.path.exists(os.path.join(run, f)):
            sys.exit(f"time_to_solve: {run}: no {f} (train it, then `metarl eval --run {run}`)")
    cfg = json.load(open(os.path.join(run, "config.json")))
    ev = json.load(open(os.path.join(run, "eval.json")))
    thr = threshold_of(ev, run)
    rows = list(csv.DictReader(open(os.path.join(run, "metrics.csv"))))
    hit = None
    if thr is not None:
        for i in range(window - 1, len(rows)):
            mean = sum(float(r["charts/episode_return"]) for r in rows[i - window + 1:i + 1]) / window
            if mean >= thr:
                hit = rows[i]
                break
    where = ("never" if hit is None else "yes") if thr is not None else "no threshold"
    # Intermediate checkpoints' evaluations, in update order; the log row of the same update
    # gives its env steps and wall time.
    evals = sorted((int(re.search(r"eval_update_(\d+)\.json$", f).group(1)), f)
                   for f in glob.glob(os.path.join(run, "eval_update_*.json")))
    by_update = {int(float(r["update"])): r for r in rows}
    first = next((u for u, f in evals if reaches(json.load(open(f)), f)), None)
    if not evals:
        ckpt_where = "not evaluated"
    elif first is None:
        ckpt_where = f"none of {len(evals)}"
    else:
        ckpt_where = f"yes ({len(evals)} evaluated)"
    row = by_update.get(first) if first is not None else None
    cells = [ev["task"], cfg["agent"]["kind"], str(cfg["seed"]), f"{where} (≥ {thr:.4g})" if thr is not None else where,
             hit["update"] if hit else "–", hit["env_steps"] if hit else "–",
             f"{float(hit['wall_s']):.1f}" if hit else "–",
             ckpt_where, str(first) if first is not None else "–", row["env_steps"] if row else "–",
             f"{float(row['wall_s']):.1f}" if row else "–",
             f"{ev['return_mean']:.2f} ± {ev['return_sem']:.2f}", "yes" if ev.get("solved") else "no",
             f"{float(rows[-1]['wall_s']):.1f}"]
    print("| " + " | ".join(cells) + " |")
PY
