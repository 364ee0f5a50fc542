#!/usr/bin/env bash
# park_runs.sh park   SPEC SWEEP_DIR PARK_DIR [--bin METARL]
# park_runs.sh unpark PARK_DIR SWEEP_DIR
#
# Carries a sweep's unfinished runs to another machine. `park` writes PARK_DIR/<run>.tar.xz
# for every run `metarl sweep --status` calls partial or trained: its files and the two checkpoints a
# resume needs (untrained.pt, and the newest resume point: final.pt, else resume.pt — the only
# one holding a replay buffer — else the last update_N.pt), each archive written whole or not
# at all. It deletes the archives of runs that are done since. Stop the sweep first (Ctrl-C:
# each run writes resume.pt), or a run's files may be newer than its checkpoint.
# `unpark` extracts each archive into SWEEP_DIR/runs/<run> where that run has no files yet,
# and leaves a run that has its own alone; `metarl sweep --spec SPEC --out SWEEP_DIR` then
# resumes them, bit for bit, as if they had never moved.
#   scripts/park_runs.sh park configs/experiments/paper_bandit.json RUNS/paper_bandit docs/sweeps/paper_bandit/parked
#   scripts/park_runs.sh unpark docs/sweeps/paper_bandit/parked RUNS/paper_bandit
set -euo pipefail
usage() { sed -n 2,3p "$0" >&2; exit 2; }

newest_resume_point() {  # the checkpoint a resume of run dir $1 starts from
  local c=$1/checkpoints best="" best_u=-1 f u
  for f in final resume; do [ -f "$c/$f.pt" ] && { echo "$c/$f.pt"; return; }; done
  for f in "$c"/update_*.pt; do
    [ -f "$f" ] || continue
    u=${f##*/update_}; u=${u%.pt}
    [ "$u" -gt "$best_u" ] && { best_u=$u; best=$f; }
  done
  echo "$best"
}

park() {
  [ $# -eq 3 ] || [ $# -eq 5 ] || usage
  local spec=$1 sweep=$2 out=$3 bin=metarl
  [ $# -eq 5 ] && { [ "$4" = --bin ] || usage; bin=$5; }
  [ -f "$sweep/sweep.json" ] || { echo "park_runs.sh: $sweep holds no sweep (no sweep.json)" >&2; exit 2; }
  local status
  status=$("$bin" sweep --spec "$spec" --out "$sweep" --status)
  mkdir -p "$out"
  local parked=0 state run dir point files
  while read -r _ state run; do
    [ -n "$run" ] || continue
    if [ "$state" = done ]; then
      [ -e "$out/$run.tar.xz" ] && { rm -f "$out/$run.tar.xz"; echo "removed $run.tar.xz: the run is done"; }
      continue
    fi
    [ "$state" = partial ] || [ "$state" = trained ] || continue
    dir=$sweep/runs/$run point=$(newest_resume_point "$sweep/runs/$run")
    [ -n "$point" ] || { echo "skip $run: no checkpoint to resume from"; continue; }
    files=$(cd "$dir" && find . -maxdepth 2 -type f ! -path "./checkpoints/*" ! -name .lock-holder -printf '%P\n')
    files+=$'\n'checkpoints/untrained.pt$'\n'checkpoints/${point##*/}
    (cd "$dir" && tar -cf - -T <(sort -u <<<"$files" | grep -v '^$')) | xz -T1 -6 >"$out/.$run.tar.xz.tmp"
    mv -f "$out/.$run.tar.xz.tmp" "$out/$run.tar.xz"
    echo "parked $run from ${point##*/} ($(du -h "$out/$run.tar.xz" | cut -f1))"
    parked=$((parked + 1))
  done <<<"$(grep -E '^ *[0-9]+ +(pending|partial|trained|done) ' <<<"$status")"
  echo "parked $parked run(s) in $out"
}

unpark() {
  [ $# -eq 2 ] || usage
  local from=$1 sweep=$2 a run dir n=0
  [ -d "$from" ] || { echo "park_runs.sh: $from is not a directory" >&2; exit 2; }
  for a in "$from"/*.tar.xz; do
    [ -f "$a" ] || continue
    run=$(basename "$a" .tar.xz) dir=$sweep/runs/$run
    if [ -n "$(ls -A "$dir" 2>/dev/null | grep -v '^\.lock-holder$')" ]; then
      echo "skip $run: $dir holds files of its own"; continue
    fi
    mkdir -p "$dir"
    xz -dc "$a" | tar -xf - -C "$dir"
    echo "unparked $run"
    n=$((n + 1))
  done
  echo "unparked $n run(s) into $sweep"
}

[ $# -ge 1 ] || usage
cmd=$1; shift
case $cmd in
  park) park "$@" ;;
  unpark) unpark "$@" ;;
  *) usage ;;
esac
