#!/usr/bin/env bash
# Runs the libFuzzer targets (fuzz/) for RUNS executions each and merges what they found new
# into the committed corpora, minimized. Prints each target's executions, time and findings
# (a finding leaves crash-*/leak-*/timeout-* beside its log in build-fuzz/findings/<target>).
#   scripts/fuzz.sh [RUNS] [target...]        RUNS default 1000000; targets default all
# Needs clang and its libFuzzer runtime (Debian: apt-get install clang), and LibTorch for the
# run-config and sweep-spec targets (scripts/install.sh brings both); not part of CI,
# which replays the committed corpora under ctest instead.
set -euo pipefail
cd "$(dirname "$0")/.."
command -v clang++ > /dev/null || { echo "fuzz.sh: clang++ not found (apt-get install clang)" >&2; exit 2; }
runs=${1:-1000000}
shift || true
targets=${*:-"checkpoint_seal pomdp_reader task_string run_config sweep_spec"}
cmake -S fuzz -B build-fuzz -DCMAKE_CXX_COMPILER=clang++ -G Ninja > /dev/null
cmake --build build-fuzz -j "${JOBS:-$(nproc)}" > build-fuzz/build.log 2>&1 || { tail -20 build-fuzz/build.log >&2; echo "fuzz.sh: the build failed (build-fuzz/build.log)" >&2; exit 2; }
for t in $targets; do
  work=build-fuzz/work/$t findings=build-fuzz/findings/$t
  rm -rf "$work" "$findings" && mkdir -p "$work" "$findings"
  max_len=4096
  [ "$t" = checkpoint_seal ] && max_len=65536  # checkpoints are tens of KB
  start=$(date +%s)
  set +e
  build-fuzz/fuzz_$t -runs="$runs" -max_len=$max_len -timeout=10 -rss_limit_mb=4096 -print_final_stats=1 \
    -artifact_prefix="$findings/" "$work" "fuzz/corpus/$t" > "$findings/log.txt" 2>&1
  code=$?
  set -e
  seconds=$(( $(date +%s) - start ))
  execs=$(grep -o 'stat::number_of_executed_units: *[0-9]*' "$findings/log.txt" | grep -o '[0-9]*$' || echo "?")
  found=$(find "$findings" -name 'crash-*' -o -name 'leak-*' -o -name 'timeout-*' -o -name 'oom-*' | wc -l)
  # Keep only inputs that add coverage to the committed corpus.
  build-fuzz/fuzz_$t -merge=1 -max_len=$max_len "fuzz/corpus/$t" "$work" > "$findings/merge.txt" 2>&1 || true
  echo "$t: $execs executions in $seconds s, exit $code, $found findings, corpus $(ls fuzz/corpus/$t | wc -l) files"
done
