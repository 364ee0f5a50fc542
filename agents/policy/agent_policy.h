#pragma once
// Any recurrent agent behind the BatchPolicy interface: acts without autograd, carrying the
// hidden state across steps. Each step runs the agent's acting step (the packed ActingStep, or
// the network's own forward: make_agent_step) on the envs still in their episode only.
#include <memory>
#include <string>
#include <vector>

#include "agents/policy/acting_step.h"
#include "agents/policy/recurrent_agent.h"
#include "envs/common/vec_env.h"

namespace metarl {

// An action from one env's acting-step outputs. Discrete: the argmax (greedy) or a sample of
// the softmax of `logits` (`probs` is scratch). Gaussian: the mean (greedy) or
// mean + exp(log_std) * N(0, 1) per dimension, written into `action`.
int sample_discrete(const float* logits, int n, bool greedy, Rng& rng, std::vector<float>& probs);
void sample_gaussian(const float* means, const float* log_std, int dim, bool greedy, Rng& rng, float* action);

class AgentPolicy final : public BatchPolicy {
 public:
  AgentPolicy(RecurrentAgent net, std::string name, uint64_t seed, const std::string& stream)
      : net_(std::move(net)), name_(std::move(name)), rng_(seed, stream, 0) {}
  std::string name() const override { return name_; }
  void begin(const VecEnv& vec) override;
  void act(const VecEnv& vec, bool greedy, ActionBatch& actions) override;
  Rng& rng() { return rng_; }
  // Acts uniformly at random (over the actions, or in the action box) instead of by the
  // network's outputs; the network still steps, so states() stays the agent's.
  void set_uniform(bool uniform) { uniform_ = uniform; }
  // Every env's recurrent state after the last act() [envs, H], row-major (the trainer keeps
  // the live rows: the update's backward runs from them instead of replaying the forward).
  const ActingStep::Matrix& states() const { return h_; }
  // With record_gates(true), a GRU's gates of the last act() [envs, 4 H] (ActingStep::gru_gates).
  void record_gates(bool record) { record_gates_ = record; }
  const ActingStep::Matrix& gates() const { return g_; }

 private:
  void act_uniform(const ActionSpace& space, ActionBatch& batch);

  RecurrentAgent net_;
  std::string name_;
  Rng rng_;
  std::unique_ptr<AgentStep> step_;
  ActingStep::Matrix h_;  // [envs, H]
  ActingStep::Matrix g_;  // [envs, 4 H] under record_gates
  bool record_gates_ = false;
  ActingStep::Matrix x_active_, h_active_;  // the active envs' rows
  std::vector<int> active_;
  std::vector<float> probs_;
  bool uniform_ = false;
};

}  // namespace metarl
