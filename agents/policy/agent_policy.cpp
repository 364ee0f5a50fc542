#include "policy/agent_policy.h"

namespace metarl {

void AgentPolicy::begin(const VecEnv& vec) { h_ = net_->initial_state(vec.size()); }

void AgentPolicy::act(const VecEnv& vec, bool greedy, ActionBatch& batch) {
  torch::NoGradGuard no_grad;
  const int n = vec.size();
  // from_blob does not copy; the forward only reads the buffer.
  const torch::Tensor x = torch::from_blob(const_cast<float*>(vec.inputs()), {1, n, vec.input_dim()});
  AgentOutput out = net_->forward(x, h_);
  h_ = out.h_last;
  if (net_->continuous()) {
    const int dim = net_->num_actions();
    const torch::Tensor mean = out.logits[0].contiguous();
    const torch::Tensor std = net_->log_std().exp().contiguous();
    const float* m = mean.data_ptr<float>();
    const float* s = std.data_ptr<float>();
    for (int i = 0; i < n; ++i) {
      if (!vec.active()[i]) continue;
      float* a = batch.row(i, dim);
      for (int d = 0; d < dim; ++d)
        a[d] = greedy ? m[i * dim + d] : m[i * dim + d] + s[d] * static_cast<float>(rng_.normal());
    }
    return;
  }
  int* actions = batch.index.data();
  const torch::Tensor probs = torch::softmax(out.logits[0], -1).contiguous();
  const float* p = probs.data_ptr<float>();
  const int a_dim = static_cast<int>(probs.size(1));
  for (int i = 0; i < n; ++i) {
    if (!vec.active()[i]) continue;
    const float* row = p + static_cast<size_t>(i) * a_dim;
    if (greedy) {
      int best = 0;
      for (int a = 1; a < a_dim; ++a)
        if (row[a] > row[best]) best = a;
      actions[i] = best;
    } else {
      actions[i] = rng_.categorical(row, a_dim);
    }
  }
}

}  // namespace metarl
