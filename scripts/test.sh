#!/usr/bin/env bash
# Installs, builds and runs the whole test suite under ctest.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install.sh
bash scripts/build.sh
cd build && ctest --output-on-failure --timeout 300 -j 2
