#pragma once
// Rollout collection: one episode in every env of a VecEnv, played by the acting step with no
// autograd, stored time-major with the recurrent states the acting step computed (the
// update's backward starts from them instead of replaying the forward).
#include <torch/torch.h>

#include <cstdint>
#include <vector>

#include "agents/policy/agent_policy.h"
#include "core/stats.h"
#include "envs/common/env.h"
#include "envs/common/vec_env.h"

namespace metarl {

struct Rollout {
  // state_size: the carried state's width (the recurrent units; an LSTM's h and c: twice
  // them); gru: the acting step's record holds the GRU's gates beside each state.
  Rollout(const VecEnv& vec, int state_size, bool gru = false);
  torch::Tensor inputs;   // [T + 1, N, D]: x_0 .. x_T, one more row than steps (x_T for a bootstrap)
  torch::Tensor actions;  // [T, N] int64, or [T, N, A] floats for box actions
  torch::Tensor rewards;  // [T, N], times the reward scale
  // The acting step's record [T, N, S] (tanh RNN: H; LSTM: h and c, 2 H) or [T, N, 5 H] (GRU:
  // the state, then its gates r, z, n, W_hn h + b_hn), what packed_recurrence's backward
  // starts from; rows past an episode's end unused.
  torch::Tensor states;
  std::vector<int> lengths;
  std::vector<uint8_t> truncated;
  int steps = 0;  // the longest episode's length: rows 0 .. steps - 1 hold data
  bool continuous = false;
  ActionBatch step_actions;
  std::vector<uint8_t> was_active;
};

// The episodes' returns, discounted returns and lengths, as the metrics average them.
struct EpisodeStats {
  RunningStats* episode_return;
  RunningStats* discounted_return;
  RunningStats* episode_length;
};

// Plays one episode per env into `out` (rewards times `reward_scale`); adds each episode to
// `stats` and returns the env steps taken.
int64_t collect_rollout(VecEnv& vec, AgentPolicy& policy, double reward_scale, Rollout& out, const EpisodeStats& stats);

}  // namespace metarl
