#include "agents/kinds/agent_kind.h"

#include <limits>

#include "agents/trainer/flat_adam.h"

namespace metarl {

double clip_threshold(double max_grad_norm) {
  return max_grad_norm > 0 ? max_grad_norm : std::numeric_limits<double>::infinity();
}

AgentKind::AgentKind(const RunConfig& config, RecurrentAgent net)
    : config_(config),
      net_(std::move(net)),
      policy_flat_(net_->policy_parameters()),
      policy_params_(policy_flat_.as_list()),
      optimizer_(policy_params_, torch::optim::AdamOptions(config.lr).eps(config.adam_eps)) {}

void AgentKind::set_progress(double progress, IntervalMetrics& metrics) {
  const double lr = config_.annealed(config_.lr, config_.lr_final, progress);
  for (auto& group : optimizer_.param_groups()) static_cast<torch::optim::AdamOptions&>(group.options()).lr(lr);
  metrics.set("charts/learning_rate", lr);
}

bool AgentKind::weights_finite() const { return torch::isfinite(policy_flat_.tensor()).all().item<bool>(); }

double AgentKind::step_policy(const FiniteCheck& check) {
  const double norm = clip_flat_gradient(policy_flat_, clip_threshold(config_.max_grad_norm));
  check(norm, "the policy gradient's norm");
  // train.behaviour "uniform": the policy did not act, so its gradient is off-policy; it stays untrained.
  if (!config_.uniform_behaviour) adam_step_flat(optimizer_, policy_flat_);
  return norm;
}

double AgentKind::step(GradientRoots roots, const UpdateBatch* /*batch*/, const AgentOutput* /*whole*/,
                       IntervalMetrics& /*metrics*/, const FiniteCheck& check) {
  optimizer_.zero_grad();
  torch::autograd::backward(roots.outputs, roots.grads);
  return step_policy(check);
}

}  // namespace metarl
