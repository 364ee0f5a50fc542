#include "agents/trainer/rollout.h"

#include <cstring>

#include "core/error.h"

namespace metarl {

Rollout::Rollout(const VecEnv& vec, int state_size, bool gru)
    : lengths(static_cast<size_t>(vec.size()), 0),
      truncated(static_cast<size_t>(vec.size()), 0),
      continuous(!vec.spec().action.discrete),
      step_actions(vec.make_actions()),
      was_active(static_cast<size_t>(vec.size()), 0) {
  const TaskSpec& spec = vec.spec();
  const int64_t T = spec.horizon, N = vec.size(), D = spec.input_dim(), A = spec.action.dim();
  inputs = torch::zeros({T + 1, N, D});
  actions = continuous ? torch::zeros({T, N, A}) : torch::zeros({T, N}, torch::kInt64);
  rewards = torch::zeros({T, N});
  states = torch::zeros({T, N, static_cast<int64_t>(state_size) * (gru ? 5 : 1)});
}

namespace {
// One step's record of every env [N, W]: the state, then (W = 5 H) the GRU's gates.
void record_states(const AgentPolicy& policy, size_t W, float* out) {
  const ActingStep::Matrix& h = policy.states();
  const auto N = static_cast<size_t>(h.rows()), H = static_cast<size_t>(h.cols());
  if (W == H) {
    std::memcpy(out, h.data(), sizeof(float) * N * H);
    return;
  }
  const ActingStep::Matrix& g = policy.gates();
  if (static_cast<size_t>(g.rows()) != N || static_cast<size_t>(g.cols()) + H != W)
    throw Error("collect_rollout: the acting step recorded no gates of the rollout's width");
  for (size_t i = 0; i < N; ++i) {
    std::memcpy(out + i * W, h.data() + i * H, sizeof(float) * H);
    std::memcpy(out + i * W + H, g.data() + i * (W - H), sizeof(float) * (W - H));
  }
}
}  // namespace

int64_t collect_rollout(VecEnv& vec, AgentPolicy& policy, double reward_scale, Rollout& out,
                        const EpisodeStats& stats) {
  const int N = vec.size();
  const int D = vec.spec().input_dim(), A = vec.spec().action.dim();
  const auto W = static_cast<size_t>(out.states.size(2));  // the record's width: H, or 5 H with a GRU's gates
  vec.reset_all();
  policy.begin(vec);
  policy.record_gates(W > static_cast<size_t>(policy.states().cols()));
  out.rewards.zero_();
  out.actions.zero_();
  int t = 0;
  float* in_ptr = out.inputs.data_ptr<float>();
  int64_t* act_ptr = out.continuous ? nullptr : out.actions.data_ptr<int64_t>();
  float* box_ptr = out.continuous ? out.actions.data_ptr<float>() : nullptr;
  float* rew_ptr = out.rewards.data_ptr<float>();
  float* states_ptr = out.states.data_ptr<float>();
  while (vec.num_active() > 0) {
    std::memcpy(in_ptr + static_cast<size_t>(t) * N * D, vec.inputs(), sizeof(float) * N * D);
    policy.act(vec, false, out.step_actions);
    record_states(policy, W, states_ptr + static_cast<size_t>(t) * N * W);
    std::memcpy(out.was_active.data(), vec.active(), N);
    vec.step(out.step_actions);
    for (int i = 0; i < N; ++i) {
      if (!out.was_active[i]) continue;
      const size_t k = static_cast<size_t>(t) * N + i;
      if (out.continuous)
        std::memcpy(box_ptr + k * A, out.step_actions.row(i, A), sizeof(float) * A);
      else
        act_ptr[k] = out.step_actions.index[i];
      rew_ptr[k] = static_cast<float>(vec.rewards()[i] * reward_scale);
    }
    ++t;
  }
  std::memcpy(in_ptr + static_cast<size_t>(t) * N * D, vec.inputs(), sizeof(float) * N * D);
  int64_t env_steps = 0;
  for (int i = 0; i < N; ++i) {
    out.lengths[i] = vec.episode_length(i);
    out.truncated[i] = vec.truncated()[i];
    env_steps += out.lengths[i];
    stats.episode_return->add(vec.episode_return(i));
    stats.discounted_return->add(vec.discounted_return(i));
    stats.episode_length->add(out.lengths[i]);
  }
  out.steps = t;
  return env_steps;
}

}  // namespace metarl
