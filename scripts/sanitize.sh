#!/usr/bin/env bash
# Builds metarl with AddressSanitizer and UndefinedBehaviorSanitizer (clang, into
# build-sanitize/, the Python module off) and runs the C++ test suite under them: a read past a
# buffer, a use after free, a leak, a signed overflow or a misaligned load fails the test that
# did it, with a stack trace. Too slow for CI's 90 minutes on two cores; run it by hand after a
# change to buffers, kernels or parsers:
#   bash scripts/sanitize.sh [ctest arguments, e.g. -R Conformance]
# LibTorch and OpenBLAS are not instrumented: ASan checks our code's accesses, and its
# container-overflow check is off (LibTorch's std::vectors are not annotated, which it would
# misread). UBSan stops at the first report (halt_on_error).
set -euo pipefail
cd "$(dirname "$0")/.."
export CC=${CC:-clang-14} CXX=${CXX:-clang++-14}
flags="-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined"
cmake -S . -B build-sanitize -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DMETARL_BUILD_PYTHON=OFF \
  -DCMAKE_CXX_FLAGS="$flags" -DCMAKE_EXE_LINKER_FLAGS="-fsanitize=address,undefined" \
  -DCMAKE_SHARED_LINKER_FLAGS="-fsanitize=address,undefined"
start=$(date +%s)
cmake --build build-sanitize --parallel "${JOBS:-$(nproc)}"
built=$(date +%s)
export ASAN_OPTIONS=${ASAN_OPTIONS:-detect_container_overflow=0:detect_leaks=1:abort_on_error=0}
export UBSAN_OPTIONS=${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}
export OPENBLAS_NUM_THREADS=1
cd build-sanitize
status=0
ctest --output-on-failure --timeout 1800 -j "${JOBS:-$(nproc)}" "$@" || status=$?
echo "sanitize.sh: build $(( built - start )) s, tests $(( $(date +%s) - built )) s, ctest exit status $status"
exit $status
