#!/usr/bin/env bash
# Installs, builds, trains RL² on tiger_s08 with the default config and prints its
# evaluation against the Bayes-optimal and random returns.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install.sh
bash scripts/build.sh
run=${1:-runs/tiger_s08_rl2}
./build/metarl train --config configs/tiger_s08/rl2.json --out "$run"
./build/metarl eval --run "$run"
