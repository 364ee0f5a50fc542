#!/usr/bin/env bash
# Installs, builds, trains RL² on tiger_s08 with the default config and prints its
# evaluation (50,000 episodes) against the Bayes-optimal and random returns.
# Usage: scripts/main.sh [RUN_DIR]   (a finished run is evaluated again, not retrained)
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install.sh
bash scripts/build.sh
run=${1:-runs/tiger_s08-rl2-main}
if [ ! -f "$run/checkpoints/final.pt" ]; then
  ./build/metarl train --config configs/tiger_s08/rl2.json --out "$run"
fi
./build/metarl eval --run "$run"
