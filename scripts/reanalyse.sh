#!/usr/bin/env bash
# reanalyse.sh SWEEP_DIR COPY_DIR [--bin METARL] [--set analysis.KEY=VALUE ...]
#
# Analyses every trained run of a sweep again with other analysis settings, in a copy, so the
# sweep's own analysis stays as it was: COPY_DIR gets the sweep file and, per run, its results
# (config, eval files, metrics, provenance) and its final and untrained checkpoints; then
# `metarl analyse --run COPY_DIR/runs/R --set ...` runs on each. A run whose copy was already
# analysed with the same --set list (recorded in its analysis/reanalysed.txt) is skipped, so
# the script resumes. `metarl report --sweep COPY_DIR` then reports the copy.
#   scripts/reanalyse.sh RUNS/paper_tiger_d07 RUNS/paper_tiger_d07_belief --set analysis.bayes_state=belief
set -euo pipefail
[ $# -ge 2 ] || { sed -n 2,10p "$0" >&2; exit 2; }
src=$1 dst=$2
shift 2
bin=metarl
sets=()
while [ $# -gt 0 ]; do
  case $1 in
    --bin) bin=$2; shift 2 ;;
    --set) sets+=(--set "$2"); shift 2 ;;
    *) echo "reanalyse.sh: unknown argument '$1'" >&2; exit 2 ;;
  esac
done
[ -f "$src/sweep.json" ] || { echo "reanalyse.sh: $src holds no sweep (no sweep.json)" >&2; exit 2; }
mkdir -p "$dst/runs"
cp "$src/sweep.json" "$dst/"
failed=0
for run in "$src"/runs/*/; do
  r=$(basename "$run") d=$dst/runs/$(basename "$run")
  [ -f "$run/checkpoints/final.pt" ] || { echo "skip $r: not trained (no checkpoints/final.pt)"; continue; }
  mkdir -p "$d/checkpoints"
  for f in "$run"/*.json "$run/metrics.csv"; do [ -f "$f" ] && cp "$f" "$d/"; done
  for c in final untrained; do
    [ -f "$d/checkpoints/$c.pt" ] || cp "$run/checkpoints/$c.pt" "$d/checkpoints/"
  done
  marker=$d/analysis/reanalysed.txt
  if [ -f "$marker" ] && [ "$(cat "$marker")" = "${sets[*]}" ]; then
    echo "skip $r: analysed so already"; continue
  fi
  if "$bin" analyse --run "$d" "${sets[@]}" > "$d/analyse.log" 2>&1; then
    printf '%s' "${sets[*]}" > "$marker"
    echo "analysed $r"
  else
    echo "FAILED $r: see $d/analyse.log"; failed=$((failed + 1))
  fi
done
[ $failed -eq 0 ]
