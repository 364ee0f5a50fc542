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
echo '{"loss": {"entropy_coef": -1}}' > "$tmp/range.json"
expect_error "loss.entropy_coef" "$bin" train --config "$tmp/range.json" --out "$tmp/r3"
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
echo '{"train": {"updates": 2, "num_envs": 2}, "agent": {"hidden_size": 8}, "eval": {"episodes": 10}}' > "$tmp/tiny.json"
"$bin" train --config "$tmp/tiny.json" --out "$tmp/run" >/dev/null 2>&1 || { echo "FAIL: tiny train"; failures=$((failures + 1)); }
echo garbage > "$tmp/bad.pt"
expect_error "bad.pt" "$bin" eval --run "$tmp/run" --checkpoint "$tmp/bad.pt" --episodes 10
# Training into an existing run is refused, and the run is untouched.
before=$(md5sum "$tmp/run/checkpoints/final.pt")
expect_error "already holds a run" "$bin" train --config "$tmp/tiny.json" --out "$tmp/run"
[ "$before" = "$(md5sum "$tmp/run/checkpoints/final.pt")" ] || { echo "FAIL: final.pt changed"; failures=$((failures + 1)); }

# [4/6]'s probes: each a clear error now.
expect_error "expected a whole number >= 1, got '0'" "$bin" eval --run "$tmp/run" --episodes 0
expect_error "--set train.lr=abc: key 'train.lr'" "$bin" train --config "$tmp/tiny.json" --set train.lr=abc --out "$tmp/r8"
printf '{"seed": 1, "agent": {"hidden_size": 8, "hidden_size": 16}}' > "$tmp/dup.json"
expect_error "key 'agent.hidden_size' appears twice" "$bin" train --config "$tmp/dup.json" --out "$tmp/r9"
expect_error "parameter 'accuracy' is given twice" "$bin" bayes --task "tiger(accuracy=0.8,accuracy=0.7)"
expect_error "not a regular file" "$bin" bayes --task "pomdp(file=/dev/zero,horizon=10)"
expect_error "needs about 24.3 GiB of memory" env METARL_MEMORY_LIMIT=8G "$bin" bayes --task "bandit(horizon=200)"
expect_error "1000000 envs x 20 steps" "$bin" train --config "$tmp/tiny.json" --set train.num_envs=1000000 --out "$tmp/r10"
mkdir -p "$tmp/old" && echo x > "$tmp/old/metrics.csv"
expect_error "is not empty (metrics.csv)" "$bin" train --config "$tmp/tiny.json" --out "$tmp/old"
# A second writer beside a live training is refused, naming the holder.
echo '{"train": {"updates": 200000, "num_envs": 2}, "agent": {"hidden_size": 8}}' > "$tmp/long.json"
"$bin" train --config "$tmp/long.json" --out "$tmp/live" >/dev/null 2>&1 &
live=$!
for _ in $(seq 50); do [ -e "$tmp/live/.lock-holder" ] && break; sleep 0.1; done
expect_error "is in use by pid $live (metarl train" "$bin" train --resume "$tmp/live"
kill -INT $live; wait $live
# Divergence is an error naming the update; the run keeps a finite checkpoint.
expect_error "training diverged at update 1" "$bin" train --config "$tmp/tiny.json" --set train.lr=1 \
  --set loss.max_grad_norm=0 --set loss.reward_scale=1e300 --out "$tmp/nan"
[ -e "$tmp/nan/checkpoints/untrained.pt" ] || { echo "FAIL: no checkpoint kept"; failures=$((failures + 1)); }

# Ordinary mistakes end in the CLI's error format (exit 2), never "internal error" or a crash.
expect_user_error() {  # expect_user_error "<text>" cmd args...: exit 2 and the text
  local want=$1
  shift
  local out code
  out=$(timeout 120 "$@" 2>&1)
  code=$?
  if [ $code -ne 2 ] || grep -q "internal error" <<<"$out" || ! grep -qF -- "$want" <<<"$out"; then
    local cmd="$*"
    echo "FAIL (exit $code, want 2 and '$want'): ${cmd:0:300}"; echo "  got: ${out:0:400}"; failures=$((failures + 1))
  else
    echo "ok: $* -> exit 2"
  fi
}
python3 -c "print('{\"a\": ' * 100000 + '1' + '}' * 100000)" > "$tmp/deep.json"
expect_user_error "nested more than 64 levels" "$bin" train --config "$tmp/deep.json" --out "$tmp/d1"
expect_user_error "nested more than 64 levels" "$bin" train --config "$tmp/tiny.json" \
  --set "train.updates=$(python3 -c "print('[' * 5000 + ']' * 5000)")" --out "$tmp/d2"
echo '[{"train": {"updates": 3}}]' > "$tmp/array.json"
expect_user_error "a config must be a JSON object, got array" "$bin" train --config "$tmp/array.json" \
  --set train.updates=5 --out "$tmp/d3"
expect_user_error "not a regular file" "$bin" train --config /dev/zero --out "$tmp/d4"
expect_user_error "not a regular file" "$bin" train --config "$tmp" --out "$tmp/d5"
echo x > "$tmp/a_file"
expect_user_error "$tmp/a_file/run" "$bin" train --config "$tmp/tiny.json" --out "$tmp/a_file/run"
expect_user_error "/proc/metarl_run" "$bin" train --config "$tmp/tiny.json" --out /proc/metarl_run
# Sizes past the memory are refused before allocating, by every command, naming the estimate.
expect_user_error "episode returns x 8 bytes" env METARL_MEMORY_LIMIT=1M "$bin" eval --run "$tmp/run" --episodes 100000
expect_user_error "episode returns x 8 bytes" env METARL_MEMORY_LIMIT=1M "$bin" bayes --task tiger_s08 --episodes 100000
expect_user_error "the analysis of $tmp/run needs about" env METARL_MEMORY_LIMIT=1M "$bin" analyse --run "$tmp/run" \
  --set analysis.train_episodes=100000
expect_user_error "$tmp/a_file/plots" "$bin" plot --run "$tmp/run" --out "$tmp/a_file/plots"
# An edited config.json does not silently change a resumed run (here extended by 2 updates).
cp -r "$tmp/run" "$tmp/edited"
python3 - "$tmp/edited/config.json" <<'PY'
import json, sys
c = json.load(open(sys.argv[1])); c["train"]["lr"] = 0.5
json.dump(c, open(sys.argv[1], "w"))
PY
expect_user_error "train.lr: 0.0007 -> 0.5" "$bin" train --resume "$tmp/edited" --set train.updates=4
[ -f "$tmp/edited/checkpoints/final.pt" ] && grep -q '"updates": 2' "$tmp/edited/config.json" ||
  { echo "FAIL: the refused extension changed the run directory"; failures=$((failures + 1)); }
expect_user_error "--allow-config-change goes with --resume" "$bin" train --config "$tmp/tiny.json" --allow-config-change \
  --out "$tmp/d6"
"$bin" train --resume "$tmp/edited" --set train.updates=4 --allow-config-change >/dev/null 2>&1 ||
  { echo "FAIL: --allow-config-change did not resume"; failures=$((failures + 1)); }
# eval never silently replaces a larger evaluation: another count goes to a file of its own;
# an eval.json of more episodes is kept unless --force.
"$bin" eval --run "$tmp/run" >/dev/null 2>&1
"$bin" eval --run "$tmp/run" --episodes 7 >/dev/null 2>&1 && [ -f "$tmp/run/eval_final_e7.json" ] ||
  { echo "FAIL: eval --episodes 7 wrote no eval_final_e7.json"; failures=$((failures + 1)); }
python3 - "$tmp/run/eval.json" <<'PY'
import json, sys
e = json.load(open(sys.argv[1])); e["episodes"] = 50000
json.dump(e, open(sys.argv[1], "w"))
PY
expect_user_error "holds an evaluation of 50000 episodes; one of 10 would replace it: add --force" \
  "$bin" eval --run "$tmp/run"
grep -q '"episodes": 50000' "$tmp/run/eval.json" || { echo "FAIL: eval.json replaced"; failures=$((failures + 1)); }
"$bin" eval --run "$tmp/run" --force >/dev/null 2>&1 && grep -q '"episodes": 10' "$tmp/run/eval.json" ||
  { echo "FAIL: eval --force did not replace it"; failures=$((failures + 1)); }
# A perfectly informative listen (accuracy 1, the schema's bound) is a task like any other.
out=$("$bin" bayes --task "tiger(accuracy=1)" --episodes 200 2>&1) && grep -q "finite_horizon_alpha  *8.5000" <<<"$out" ||
  { echo "FAIL: tiger(accuracy=1): $out"; failures=$((failures + 1)); }

echo "$failures failures"
[ $failures -eq 0 ]
