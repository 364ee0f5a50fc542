#!/usr/bin/env bash
# `cmake --install` into a fresh prefix: the CLI runs from there, the configs and .POMDP
# files are installed, and (when built) the installed Python module imports.
set -euo pipefail
build=$1
python=${2:-}
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
cmake --install "$build" --prefix "$tmp" >/dev/null
"$tmp/bin/metarl" --version
for f in share/metarl/configs/tiger_s08/rl2.json share/metarl/data/pomdp/tiger.95.POMDP share/doc/metarl/LICENSE; do
  [ -f "$tmp/$f" ] || { echo "not installed: $f"; exit 1; }
done
(cd "$tmp/share/metarl" && "$tmp/bin/metarl" bayes --task "pomdp(file=data/pomdp/tiger.95.POMDP,horizon=3)" \
  --episodes 100 --json >/dev/null)
if [ -n "$python" ]; then
  PYTHONPATH="$tmp/lib/python3/dist-packages" "$python" -c \
    "import metarl, sys; assert metarl.__file__.startswith('$tmp'), metarl.__file__; print(metarl.__version__)"
fi
