#!/usr/bin/env bash
# Extending a finished run (`train --resume RUN --set train.updates=N`): with constant
# schedules it ends with the metrics, bit for bit, of a run trained for N updates from the
# start; a run whose schedules depend on its length is refused with the reason.
set -euo pipefail
bin=$1
src=$2
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
export OPENBLAS_NUM_THREADS=1

for kind in rl2 predictive; do
  const=(--set train.lr_final=-1 --set loss.entropy_coef_final=-1 --set vae.lr_final=-1 --set train.log_interval=10
         --set train.checkpoint_interval=20)
  "$bin" train --config "$src/configs/tiger_s08/$kind.json" --out "$tmp/$kind-60" --set train.updates=60 "${const[@]}" \
    >/dev/null 2>&1
  "$bin" train --config "$src/configs/tiger_s08/$kind.json" --out "$tmp/$kind-40" --set train.updates=40 "${const[@]}" \
    >/dev/null 2>&1
  "$bin" train --resume "$tmp/$kind-40" --set train.updates=60 >"$tmp/extend.out" 2>&1 || { cat "$tmp/extend.out"; exit 1; }
  python3 "$src/tests/cli/same_metrics.py" "$tmp/$kind-60/metrics.csv" "$tmp/$kind-40/metrics.csv" 6
  grep -q '"updates": 60' "$tmp/$kind-40/config.json" || { echo "config.json must record the new length"; exit 1; }
  for f in update_20 update_40 final; do
    [ -f "$tmp/$kind-40/checkpoints/$f.pt" ] || { echo "$kind: missing $f.pt after the extension"; exit 1; }
  done
done

# Refusals name the reason and leave the run as it was.
"$bin" train --config "$src/configs/tiger_s08/rl2.json" --out "$tmp/annealed" --set train.updates=20 >/dev/null 2>&1
cp "$tmp/annealed/config.json" "$tmp/config.before"
expect_refusal() {
  local what=$1; shift
  if "$bin" "$@" >"$tmp/err.out" 2>&1; then echo "must be refused: $*"; exit 1; fi
  grep -q "$what" "$tmp/err.out" || { echo "expected '$what' in:"; cat "$tmp/err.out"; exit 1; }
}
expect_refusal "train.lr anneals from 0.0007 to 0 over train.updates" train --resume "$tmp/annealed" --set train.updates=40
expect_refusal "only --set train.updates=N" train --resume "$tmp/annealed" --set train.lr=0.001
expect_refusal "does not extend it (it has 60)" train --resume "$tmp/rl2-40" --set train.updates=50
expect_refusal "has finished (checkpoints/final.pt exists): nothing to resume" train --resume "$tmp/annealed"
cmp -s "$tmp/annealed/config.json" "$tmp/config.before" || { echo "a refused extension changed config.json"; exit 1; }
[ -f "$tmp/annealed/checkpoints/final.pt" ] || { echo "a refused extension moved final.pt"; exit 1; }
