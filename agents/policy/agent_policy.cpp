#include "policy/agent_policy.h"

#include <algorithm>
#include <cmath>

namespace metarl {

void AgentPolicy::begin(const VecEnv& vec) {
  // The weights are read afresh each episode batch: they change with every update and load.
  step_ = std::make_unique<ActingStep>(net_->acting_weights());
  c10::InferenceMode inference;
  const torch::Tensor h0 = net_->initial_state(vec.size()).contiguous();
  h_ = Eigen::Map<const ActingStep::Matrix>(h0.data_ptr<float>(), vec.size(), h0.size(2));
}

void AgentPolicy::act(const VecEnv& vec, bool greedy, ActionBatch& batch) {
  const int n = vec.size(), D = vec.input_dim();
  // Envs whose episode has ended get no work: only the active rows go through the step.
  active_.clear();
  for (int i = 0; i < n; ++i)
    if (vec.active()[i]) active_.push_back(i);
  const auto m = static_cast<int64_t>(active_.size());
  x_active_.resize(m, D);
  h_active_.resize(m, h_.cols());
  for (int64_t r = 0; r < m; ++r) {
    x_active_.row(r) = Eigen::Map<const Eigen::RowVectorXf>(vec.inputs() + static_cast<size_t>(active_[r]) * D, D);
    h_active_.row(r) = h_.row(active_[r]);
  }
  const ActingStep::Matrix& out = (*step_)(x_active_, h_active_);
  for (int64_t r = 0; r < m; ++r) h_.row(active_[r]) = h_active_.row(r);

  if (net_->continuous()) {
    const int dim = net_->num_actions();
    const torch::Tensor log_std = net_->log_std();
    const float* log_s = log_std.data_ptr<float>();
    for (int64_t r = 0; r < m; ++r) {
      float* a = batch.row(active_[r], dim);
      for (int d = 0; d < dim; ++d)
        a[d] = greedy ? out(r, d) : out(r, d) + std::exp(log_s[d]) * static_cast<float>(rng_.normal());
    }
    return;
  }
  const auto a_dim = static_cast<int>(out.cols());
  probs_.resize(a_dim);
  for (int64_t r = 0; r < m; ++r) {
    // softmax, shifted by the largest logit
    const float top = out.row(r).maxCoeff();
    float sum = 0;
    for (int a = 0; a < a_dim; ++a) sum += probs_[a] = std::exp(out(r, a) - top);
    for (float& p : probs_) p /= sum;
    int& action = batch.index[active_[r]];
    action = greedy ? static_cast<int>(std::max_element(probs_.begin(), probs_.end()) - probs_.begin())
                    : rng_.categorical(probs_.data(), a_dim);
  }
}

}  // namespace metarl
