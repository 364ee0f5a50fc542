#!/usr/bin/env bash
# State machine simulation of a committed sweep archive's runs (`metarl report --archive-runs
# --keep-checkpoints`: each run with checkpoints/untrained.pt and final.pt), outside the
# checkout: copies ARCHIVE to OUT (once), then runs `metarl analyse` on every run that has no
# analysis/sms.json yet, JOBS at a time, each with the given analysis overrides (--set). Resumable: a
# stopped call is called again and goes on with the runs left. Then `metarl report --sweep OUT`.
#   bash scripts/analyse_archive.sh ARCHIVE OUT METARL [JOBS] [analysis.key=value ...]
set -euo pipefail
archive=${1:?archive (a docs/sweeps/<name> directory)}
out=${2:?output sweep directory (outside the checkout)}
metarl=${3:?metarl binary}
jobs=${4:-1}
shift $(( $# < 4 ? $# : 4 ))
sets=("$@")
[ -f "$archive/archive.json" ] || { echo "error: $archive: no archive.json (not a report --archive-runs directory)" >&2; exit 2; }
if [ ! -d "$out" ]; then
  mkdir -p "$(dirname "$out")"
  cp -r "$archive" "$out.partial" && mv "$out.partial" "$out"
fi
todo=()
for run in "$out"/runs/*/; do
  run=${run%/}
  [ -f "$run/analysis/sms.json" ] && continue
  if [ ! -f "$run/checkpoints/final.pt" ]; then
    echo "error: $run: no checkpoints/final.pt (archive it with --keep-checkpoints)" >&2
    exit 2
  fi
  todo+=("$run")
done
echo "$(basename "$out"): ${#todo[@]} run(s) to analyse, $jobs at a time"
export OPENBLAS_NUM_THREADS=1 OMP_NUM_THREADS=1
printf '%s\n' "${todo[@]}" | xargs -r -P "$jobs" -I{} sh -c '
  run=$1; shift
  if "$0" analyse --run "$run" "$@" > "$run/analyse.log" 2>&1; then echo "done $run"; else echo "FAILED $run (see $run/analyse.log)"; fi
' "$metarl" {} "${sets[@]/#/--set=}" 
