#!/usr/bin/env bash
# The CLI's error cases: each must exit non-zero and name the key, file or task at fault.
set -u
bin=$1
src=$2
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
failures=0

expect_error() {  # expect_error "<text the message must contain>" cmd args...
  local want=$1
  shift
  local out code
  out=$("$@" 2>&1)
  code=$?
  if [ $code -eq 0 ]; then
    echo "FAIL (exit 0): $*"; failures=$((failures + 1))
  elif ! grep -qF -- "$want" <<<"$out"; then
    echo "FAIL (message lacks '$want'): $*"; echo "  got: $out"; failures=$((failures + 1))
  else
    echo "ok: $* -> exit $code"
  fi
}

echo '{"train": {"updatez": 5}}' > "$tmp/unknown.json"
expect_error "train.updatez" "$bin" train --config "$tmp/unknown.json" --out "$tmp/r1"
expect_error "$tmp/unknown.json" "$bin" train --config "$tmp/unknown.json" --out "$tmp/r1"
echo '{"train": {"updates": "ten"}}' > "$tmp/type.json"
expect_error "train.updates" "$bin" train --config "$tmp/type.json" --out "$tmp/r2"
echo '{"a2c": {"entropy_coef": -1}}' > "$tmp/range.json"
expect_error "a2c.entropy_coef" "$bin" train --config "$tmp/range.json" --out "$tmp/r3"
echo '{"task": "tigr_s08"}' > "$tmp/task.json"
expect_error "tigr_s08" "$bin" train --config "$tmp/task.json" --out "$tmp/r4"
expect_error "key 'task'" "$bin" train --config "$tmp/task.json" --out "$tmp/r4"
echo '{"task": "tiger(accuracy=1.5)"}' > "$tmp/param.json"
expect_error "accuracy" "$bin" train --config "$tmp/param.json" --out "$tmp/r5"
echo '{"seed": 1,' > "$tmp/broken.json"
expect_error "invalid JSON" "$bin" train --config "$tmp/broken.json" --out "$tmp/r6"
expect_error "$tmp/missing.json" "$bin" train --config "$tmp/missing.json"
expect_error "train.nope" "$bin" train --config "$src/configs/tiger_s08/rl2.json" --set train.nope=3 --out "$tmp/r7"
expect_error "vae.kl_coef" "$bin" train --config "$src/configs/tiger_s08/no_kl.json" --set vae.kl_coef=0.5 --out "$tmp/r8"
expect_error "agent.bottleneck" "$bin" train --config "$src/configs/tiger_s08/predictive.json" --set agent.bottleneck=5 \
  --out "$tmp/r9"
expect_error "agent.kind" "$bin" train --config "$src/configs/tiger_s08/rl2.json" --set agent.kind=varibad --out "$tmp/r10"
expect_error "unknown task 'nosuchtask'" "$bin" bayes --task nosuchtask
expect_error "stay_prob" "$bin" bayes --task "tiger(stay_prob=2)"
expect_error "no config.json" "$bin" eval --run "$tmp/not_a_run"
expect_error "--run" "$bin" eval
expect_error "nosuchcommand" "$bin" nosuchcommand
# No run directory may be created by a config that fails validation.
for d in r1 r2 r3 r4 r5 r6 r7; do
  if [ -e "$tmp/$d" ]; then echo "FAIL: $tmp/$d was created by a rejected config"; failures=$((failures + 1)); fi
done

# A corrupt checkpoint in a real run directory.
echo '{"train": {"updates": 2, "num_envs": 2}, "agent": {"hidden_size": 8}}' > "$tmp/tiny.json"
"$bin" train --config "$tmp/tiny.json" --out "$tmp/run" >/dev/null 2>&1 || { echo "FAIL: tiny train"; failures=$((failures + 1)); }
echo garbage > "$tmp/bad.pt"
expect_error "bad.pt" "$bin" eval --run "$tmp/run" --checkpoint "$tmp/bad.pt" --episodes 10
# Training into an existing run is refused, and the run is untouched.
before=$(md5sum "$tmp/run/checkpoints/final.pt")
expect_error "already holds a run" "$bin" train --config "$tmp/tiny.json" --out "$tmp/run"
[ "$before" = "$(md5sum "$tmp/run/checkpoints/final.pt")" ] || { echo "FAIL: final.pt changed"; failures=$((failures + 1)); }

echo "$failures failures"
[ $failures -eq 0 ]
