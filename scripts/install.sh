#!/usr/bin/env bash
# Installs every Debian package that metarl's build, tests and benchmarks need, and makes
# OpenBLAS provide libblas.so.3 (Debian's LibTorch multiplies matrices through it; the
# reference BLAS is several times slower). Safe to run any number of times.
set -euo pipefail

SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi

PACKAGES=(
  build-essential cmake ninja-build git
  xz-utils  # scripts/park_runs.sh compresses the runs it carries to another machine
  libtorch-dev libeigen3-dev libcli11-dev nlohmann-json3-dev libspdlog-dev libfmt-dev
  googletest libgtest-dev libbenchmark-dev
  libopenblas0-pthread libblas-dev  # libblas-dev: the link-time libblas.so (OpenBLAS serves it at run time)
  python3-torch python3-numpy  # the Python reference bench/python/rl2_tiger.py (same LibTorch)
  pybind11-dev python3-dev  # the Python module `metarl` (python/), built against /usr/bin/python3
  librsvg2-bin  # rsvg-convert: `metarl plot` writes PNG beside each SVG when it is present
  slurm-wlm munge  # `metarl sweep --backend slurm`; the tests start a one-node cluster (scripts/slurm_local.sh)
)

missing=()
for p in "${PACKAGES[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  echo "install.sh: installing ${missing[*]}"
  $SUDO apt-get update -q
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -q --no-install-recommends "${missing[@]}"
else
  echo "install.sh: all packages present"
fi

# Point libblas.so.3 at OpenBLAS (it has the highest priority, but an admin may have pinned
# the reference BLAS by hand).
arch_blas="libblas.so.3-$(dpkg-architecture -qDEB_HOST_MULTIARCH 2>/dev/null || echo x86_64-linux-gnu)"
openblas=$(update-alternatives --list "$arch_blas" 2>/dev/null | grep openblas | head -n 1 || true)
if [ -n "$openblas" ]; then
  $SUDO update-alternatives --set "$arch_blas" "$openblas" >/dev/null
  echo "install.sh: libblas.so.3 -> $openblas"
else
  echo "install.sh: warning: no OpenBLAS alternative for $arch_blas found" >&2
fi
