#!/usr/bin/env bash
# Configures and builds metarl (Release) into ./build. Shared by the README commands,
# .ci/run and docker/Dockerfile.
set -euo pipefail
cd "$(dirname "$0")/.."
generator=()
command -v ninja >/dev/null 2>&1 && generator=(-G Ninja)
cmake -S . -B build "${generator[@]}" -DCMAKE_BUILD_TYPE=Release "$@"
cmake --build build --parallel "$(nproc)"
