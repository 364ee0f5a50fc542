#pragma once
// An agent kind's training state: its network, the optimizer of what the RL algorithm
// trains, and whatever the kind trains beside it (the predictive kinds' VAE, its optimizer,
// noise stream and replay buffer). The algorithms (A2C, PPO) compute gradients at the
// network's outputs and hand them to step(); the trainer saves and restores through here.
// This base class is RL²: one optimizer over every parameter, nothing else.
#include <torch/torch.h>

#include <functional>
#include <string>
#include <vector>

#include "agents/policy/recurrent_agent.h"
#include "agents/recurrence/packed_steps.h"
#include "agents/trainer/checkpoint.h"
#include "agents/trainer/flat_parameters.h"
#include "agents/trainer/metrics.h"
#include "agents/trainer/run_config.h"

namespace metarl {

// Outputs of a forward pass and the loss's gradient at each, for one backward pass.
struct GradientRoots {
  std::vector<torch::Tensor> outputs, grads;
  void add(torch::Tensor output, torch::Tensor grad) {
    outputs.push_back(std::move(output));
    grads.push_back(std::move(grad));
  }
};

// The update's episodes, for what the kind trains on them.
struct UpdateBatch {
  torch::Tensor episode_inputs;  // [t + 1, N, D]
  const std::vector<int>* lengths = nullptr;
  const PackedSteps* packed = nullptr;  // all N episodes
  torch::Tensor packed_inputs;          // packed->gather(episode_inputs)
  int steps = 0;                        // t, the longest episode
  int num_envs = 0;
};

// Stops the run if `value` (named by `what`) is not finite.
using FiniteCheck = std::function<void(double value, const char* what)>;

class AgentKind {
 public:
  AgentKind(const RunConfig& config, RecurrentAgent net);
  virtual ~AgentKind() = default;
  AgentKind(const AgentKind&) = delete;
  AgentKind& operator=(const AgentKind&) = delete;

  const RecurrentAgent& net() const { return net_; }
  // metrics.csv columns of the kind's own training, after the algorithm's.
  virtual void declare_metrics(IntervalMetrics& /*metrics*/) const {}
  // A line for train.log describing that training (empty: none).
  virtual std::string describe() const { return {}; }
  // The learning rates at `progress` (0 at the first update, 1 at the last).
  virtual void set_progress(double progress, IntervalMetrics& metrics);
  // Whether the update's policy pass must build the encoder's graph (predictive kinds that
  // train their VAE on the rollout itself).
  virtual bool policy_pass_needs_encoder_graph() const { return true; }
  // Whether a policy step (step() without a batch) leaves the recurrent states of the
  // rollout's episodes as they were: then a later pass may start from the acting step's.
  virtual bool policy_step_keeps_states() const { return false; }
  // One backward pass from `roots` and one optimizer step. With `batch` (once per update)
  // the step also carries the kind's own training on it; `whole` is the policy pass's output
  // when that pass covered all of `batch` (the VAE reuses its encoding). Returns the policy
  // gradient's norm before clipping.
  virtual double step(GradientRoots roots, const UpdateBatch* batch, const AgentOutput* whole, IntervalMetrics& metrics,
                      const FiniteCheck& check);

  // Checkpoints: the optimizers, and what else the kind keeps (`resume_point`: the replay
  // buffer, which only resume.pt holds).
  virtual Optimizers optimizers() { return {&optimizer_}; }
  virtual void save_state(TrainingState& /*state*/, bool /*resume_point*/) const {}
  // After the weights were loaded from `from`: the kind's own state, and its buffers rebound.
  virtual void restore_state(const TrainingState& /*state*/, const std::string& /*from*/, bool /*resumed*/) {}
  virtual void weights_loaded() { policy_flat_.repack(); }
  // Whether every trained weight is finite (a checkpoint must not hold an overflowed step).
  virtual bool weights_finite() const;

 protected:
  // Clips the policy gradient, checks it and takes the optimizer's step; returns the norm.
  double step_policy(const FiniteCheck& check);

  const RunConfig config_;  // a copy: the kind may outlive the caller's config
  RecurrentAgent net_;
  // Packed into one buffer: the optimizer step and clipping are then a few ops in all.
  FlatParameters policy_flat_;
  std::vector<torch::Tensor> policy_params_;
  torch::optim::Adam optimizer_;
};

// The maximum gradient norm a *_max_grad_norm key gives (0: no clipping).
double clip_threshold(double max_grad_norm);

}  // namespace metarl
