#!/usr/bin/env bash
# The training-fidelity changes of issue [1/6], added one at a time on top of each variant's
# default config (configs/<variant>/<kind>.json), per variant x agent kind x seed:
#   0-bootstrap  the binary before the changes (BASE_DIR), whose horizon was a truncation
#                bootstrapped with V(x_T); its configs predate the new keys
#   1-horizon    the horizon ends the episode (no bootstrap), LibTorch init, no embeddings
#   2-init       + the authors' initialization (orthogonal RNN, normc Linear layers)
#   3-embed      + per-stream ReLU input embeddings of width 8
#   4-replay     + the VAE trained on a 100,000-episode replay buffer, batches of 25
#                (predictive kinds only)
#   5-obs        + the policy MLP reads o_t beside b_t (agent.policy_obs; predictive kinds
#                only; a deviation from the paper's model, changes nothing without observations)
# Two runs at a time (one per core). Finished runs (eval.json present) are skipped; a run
# stopped half-way is resumed. Then prints the table (scripts/fidelity_table.py).
# Usage: scripts/fidelity_ablation.sh OUT_DIR "VARIANT ..." "KIND ..." "STEP ..." SEED ...
#   e.g. BASE_DIR=/tmp/metarl_base scripts/fidelity_ablation.sh runs/fidelity \
#          "oracle tiger_s08" "rl2 predictive" "0-bootstrap 1-horizon 2-init 3-embed 4-replay" 1 2 3
set -euo pipefail
cd "$(dirname "$0")/.."
usage='usage: scripts/fidelity_ablation.sh OUT_DIR "VARIANT ..." "KIND ..." "STEP ..." SEED ...'
out=${1:?$usage}
read -r -a variants <<<"${2:?$usage}"
read -r -a kinds <<<"${3:?$usage}"
read -r -a steps <<<"${4:?$usage}"
shift 4
seeds=("$@")
[ ${#seeds[@]} -gt 0 ] || { echo "$usage" >&2; exit 2; }
# Every step starts from the default configs as they were before the changes (BASE_DIR, a
# checkout of the commit before them, built into BASE_DIR/build), so the table holds the
# changes alone, not later config edits.
BASE_DIR=${BASE_DIR:?set BASE_DIR to a built checkout of the commit before the changes (see docs/results.md)}
export BASE_BIN=$BASE_DIR/build/metarl CONFIG_DIR=$BASE_DIR/configs
export NEW_BIN=${NEW_BIN:-$PWD/build/metarl}

step_sets() {  # the --set arguments of a step (steps 1-4 on the new binary)
  case $1 in
    0-bootstrap) echo "" ;;
    1-horizon) echo "--set agent.init=torch --set agent.embed_dim=0 --set vae.buffer_episodes=0" ;;
    2-init) echo "--set agent.init=authors --set agent.embed_dim=0 --set vae.buffer_episodes=0" ;;
    3-embed) echo "--set agent.init=authors --set agent.embed_dim=8 --set vae.buffer_episodes=0" ;;
    4-replay) echo "--set agent.init=authors --set agent.embed_dim=8 --set vae.buffer_episodes=100000 --set vae.batch_episodes=25" ;;
    5-obs) echo "$(step_sets 4-replay) --set agent.policy_obs=true" ;;
    *) echo "unknown step $1" >&2; return 2 ;;
  esac
}
export -f step_sets

run_one() {
  local v k step seed
  IFS=: read -r v k step seed <<<"$1"
  local dir="$out/$v-$k-$step-seed$seed" bin=$NEW_BIN
  [ -f "$dir/eval.json" ] && return 0
  [ "$step" = 0-bootstrap ] && bin=$BASE_BIN
  if [ -f "$dir/config.json" ] && [ ! -f "$dir/checkpoints/final.pt" ]; then
    "$bin" train --resume "$dir" >>"$dir.train.out" 2>&1
  elif [ ! -f "$dir/checkpoints/final.pt" ]; then
    rm -rf "$dir"
    # shellcheck disable=SC2046
    "$bin" train --config "$CONFIG_DIR/$v/$k.json" --set seed="$seed" $(step_sets "$step") --out "$dir" >"$dir.train.out" 2>&1
  fi
  "$bin" eval --run "$dir" --json >"$dir.eval.out" 2>&1
}
export -f run_one
export out
mkdir -p "$out"
jobs=()
for seed in "${seeds[@]}"; do
  for v in "${variants[@]}"; do
    for k in "${kinds[@]}"; do
      for s in "${steps[@]}"; do
        case $s in 4-replay | 5-obs) [ "$k" = rl2 ] && continue ;; esac
        step_sets "$s" >/dev/null
        jobs+=("$v:$k:$s:$seed")
      done
    done
  done
done
printf '%s\n' "${jobs[@]}" | xargs -P 2 -I{} bash -c 'run_one {}'
python3 scripts/fidelity_table.py "$out"
