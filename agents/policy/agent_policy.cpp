#include "agents/policy/agent_policy.h"

#include <algorithm>
#include <cmath>

#include "agents/policy/network_step.h"

namespace metarl {

int sample_discrete(const float* logits, int n, bool greedy, Rng& rng, std::vector<float>& probs) {
  // softmax, shifted by the largest logit
  probs.resize(n);
  const float top = *std::max_element(logits, logits + n);
  float sum = 0;
  for (int a = 0; a < n; ++a) sum += probs[a] = std::exp(logits[a] - top);
  for (float& p : probs) p /= sum;
  return greedy ? static_cast<int>(std::max_element(probs.begin(), probs.end()) - probs.begin())
                : rng.categorical(probs.data(), n);
}

void sample_gaussian(const float* means, const float* log_std, int dim, bool greedy, Rng& rng, float* action) {
  for (int d = 0; d < dim; ++d)
    action[d] = greedy ? means[d] : means[d] + std::exp(log_std[d]) * static_cast<float>(rng.normal());
}

void AgentPolicy::act_uniform(const ActionSpace& space, ActionBatch& batch) {
  for (const int i : active_) {
    if (space.discrete) {
      batch.index[i] = static_cast<int>(rng_.below(static_cast<uint64_t>(space.n)));
    } else {
      float* a = batch.row(i, space.dim());
      for (int d = 0; d < space.dim(); ++d) a[d] = static_cast<float>(rng_.uniform(space.low[d], space.high[d]));
    }
  }
}

void AgentPolicy::begin(const VecEnv& vec) {
  // The weights are read afresh each episode batch: they change with every update and load.
  step_ = make_agent_step(net_);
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
  if (record_gates_ && step_->gru_gates().size() > 0) {
    g_.resize(n, step_->gru_gates().cols());
    for (int64_t r = 0; r < m; ++r) g_.row(active_[r]) = step_->gru_gates().row(r);
  }
  if (uniform_) {
    act_uniform(vec.spec().action, batch);
    return;
  }

  if (net_->continuous()) {
    const int dim = net_->num_actions();
    const torch::Tensor log_std = net_->log_std();
    for (int64_t r = 0; r < m; ++r)
      sample_gaussian(&out(r, 0), log_std.data_ptr<float>(), dim, greedy, rng_, batch.row(active_[r], dim));
    return;
  }
  for (int64_t r = 0; r < m; ++r)
    batch.index[active_[r]] = sample_discrete(&out(r, 0), static_cast<int>(out.cols()), greedy, rng_, probs_);
}

}  // namespace metarl
