#include "policy/agent_policy.h"

namespace metarl {

void AgentPolicy::begin(const VecEnv& vec) {
  c10::InferenceMode inference;
  h_ = net_->initial_state(vec.size());
}

void AgentPolicy::act(const VecEnv& vec, bool greedy, ActionBatch& batch) {
  // Inference mode: no autograd bookkeeping at all (version counters, views), the cheapest
  // way through LibTorch's dispatcher for the many small ops of one step.
  c10::InferenceMode inference;
  const int n = vec.size();
  // from_blob does not copy; the forward only reads the buffer.
  const torch::Tensor x = torch::from_blob(const_cast<float*>(vec.inputs()), {1, n, vec.input_dim()});
  // Envs whose episode has ended need no forward: only the active rows go through the network
  // (`row[i]` is env i's row of the output) once that saves more than the gather and scatter
  // cost, a few small ops (~10 us): when the skipped recurrent multiply-adds, finished x H^2,
  // reach ~5e5. Measured on tiger_s08, 16 envs: at 64 units compacting every step made
  // training 30% slower; evaluation's 1,000 envs and 256-unit agents gain. Results are the same
  // bit for bit either way (the rows do not interact).
  std::vector<int64_t>& row = rows_;
  row.assign(n, -1);
  AgentOutput out;
  const int64_t finished = n - vec.num_active(), hidden = h_.size(2);
  if (finished * hidden * hidden >= compact_above_) {
    active_.clear();
    for (int i = 0; i < n; ++i)
      if (vec.active()[i]) row[i] = static_cast<int64_t>(active_.size()), active_.push_back(i);
    const torch::Tensor index = torch::from_blob(active_.data(), {static_cast<int64_t>(active_.size())}, torch::kInt64);
    out = net_->forward(x.index_select(1, index), h_.index_select(1, index));
    h_.index_copy_(1, index, out.h_last);
  } else {
    for (int i = 0; i < n; ++i) row[i] = i;
    out = net_->forward(x, h_);
    h_ = out.h_last;
  }
  if (net_->continuous()) {
    const int dim = net_->num_actions();
    const torch::Tensor mean = out.logits[0].contiguous();
    const torch::Tensor std = net_->log_std().exp().contiguous();
    const float* m = mean.data_ptr<float>();
    const float* s = std.data_ptr<float>();
    for (int i = 0; i < n; ++i) {
      if (!vec.active()[i]) continue;
      float* a = batch.row(i, dim);
      const int64_t r = row[i];
      for (int d = 0; d < dim; ++d)
        a[d] = greedy ? m[r * dim + d] : m[r * dim + d] + s[d] * static_cast<float>(rng_.normal());
    }
    return;
  }
  int* actions = batch.index.data();
  const torch::Tensor probs = torch::softmax(out.logits[0], -1).contiguous();
  const float* p = probs.data_ptr<float>();
  const int a_dim = static_cast<int>(probs.size(1));
  for (int i = 0; i < n; ++i) {
    if (!vec.active()[i]) continue;
    const float* pi = p + static_cast<size_t>(row[i]) * a_dim;
    if (greedy) {
      int best = 0;
      for (int a = 1; a < a_dim; ++a)
        if (pi[a] > pi[best]) best = a;
      actions[i] = best;
    } else {
      actions[i] = rng_.categorical(pi, a_dim);
    }
  }
}

}  // namespace metarl
