#pragma once
// The predictive agent kinds (method §3.2): the policy trained by the RL algorithm on the
// bottleneck, and the encoder with its decoders trained as a VAE by their own optimizer,
// one or more steps per update, on the rollout or on episodes replayed from a buffer.
// `predictive`, `no_kl` (beta_KL = 0) and `joint_rl` (the policy gradient also reaches the
// encoder) differ only in their traits.
#include <memory>

#include "agents/kinds/agent_kind.h"
#include "agents/predictive/episode_buffer.h"
#include "agents/predictive/predictive.h"
#include "agents/predictive/vae_loss.h"
#include "agents/predictive/vae_options.h"
#include "core/rng.h"
#include "envs/common/env.h"

namespace metarl {

class PredictiveKind : public AgentKind {
 public:
  PredictiveKind(const RunConfig& config, const TaskSpec& spec, RecurrentAgent net);
  void declare_metrics(IntervalMetrics& metrics) const override;
  std::string describe() const override;
  void set_progress(double progress, IntervalMetrics& metrics) override;
  bool policy_pass_needs_encoder_graph() const override { return !buffer_; }
  bool policy_step_keeps_states() const override { return !config_.kind.policy_gradient_to_encoder; }
  double step(GradientRoots roots, const UpdateBatch* batch, const AgentOutput* whole, IntervalMetrics& metrics,
              const FiniteCheck& check) override;
  Optimizers optimizers() override { return {&optimizer_, &vae_optimizer_}; }
  void save_state(TrainingState& state, bool resume_point) const override;
  void restore_state(const TrainingState& state, const std::string& from, bool resumed) override;
  void weights_loaded() override;
  bool weights_finite() const override;

 private:
  // The VAE's loss on one batch: the update's episodes, or a batch replayed from the buffer.
  VAELoss vae_step_loss(const UpdateBatch& batch, const AgentOutput* whole, int step);
  // Clips, checks and applies the VAE's gradient.
  void step_vae(IntervalMetrics* metrics, const FiniteCheck& check);

  const VAEOptions options_;  // the vae.* keys
  PredictiveNetImpl* vae_;
  TaskSpec spec_;
  FlatParameters vae_flat_;
  std::vector<torch::Tensor> vae_params_;
  torch::optim::Adam vae_optimizer_;
  VAESettings settings_;
  Rng vae_rng_;
  std::unique_ptr<EpisodeBuffer> buffer_;
};

RecurrentAgent make_predictive_net(const RunConfig& config, const TaskSpec& spec);

}  // namespace metarl
