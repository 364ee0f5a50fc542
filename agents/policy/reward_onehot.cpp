#include "agents/policy/reward_onehot.h"

#include <algorithm>
#include <cmath>
#include <cstring>

#include "core/error.h"

namespace metarl {

RewardOneHot::RewardOneHot(int obs_dim, int action_width, std::vector<float> values)
    : obs_dim_(obs_dim), action_width_(action_width), values_(std::move(values)) {
  if (values_.size() < 2) throw Error("reward one-hot: the task needs a finite set of at least two reward values");
  if (action_width_ < 1) throw Error("reward one-hot: the first step is told by its all-zero action one-hot");
  values_tensor_ = torch::tensor(values_);
}

RewardOneHot reward_onehot_for(const TaskSpec& spec) {
  const bool finite =
      spec.reward_likelihood == Likelihood::Bernoulli || spec.reward_likelihood == Likelihood::Categorical;
  if (!finite || spec.reward_values.size() < 2 || !spec.action.discrete)
    throw Error("task " + spec.id + " has " +
                (!spec.action.discrete ? std::string("continuous actions")
                                       : std::string("no finite set of reward values (") +
                                             likelihood_name(spec.reward_likelihood) + " rewards)") +
                "; a reward one-hot needs a finite set of rewards and a discrete action's one-hot");
  return RewardOneHot(spec.obs_dim, spec.action.input_width(),
                      std::vector<float>(spec.reward_values.begin(), spec.reward_values.end()));
}

int RewardOneHot::nearest(float reward) const {
  int best = 0;
  for (int k = 1; k < classes(); ++k)
    if (std::abs(reward - values_[k]) < std::abs(reward - values_[best])) best = k;
  return best;
}

torch::Tensor RewardOneHot::encode(const torch::Tensor& inputs) const {
  if (inputs.scalar_type() == torch::kFloat && !inputs.requires_grad()) {
    // Row by row, as the acting step (no chain of tensor ops per update).
    const torch::Tensor x = inputs.contiguous();
    const int64_t D = x.size(-1), rows = x.numel() / std::max<int64_t>(1, D);
    std::vector<int64_t> shape = x.sizes().vec();
    shape.back() = output_dim(static_cast<int>(D));
    torch::Tensor out = torch::empty(shape, x.options());
    encode_rows(x.data_ptr<float>(), rows, D, out.data_ptr<float>(), shape.back());
    return out;
  }
  const int64_t prefix = obs_dim_ + action_width_;
  const torch::Tensor kept = inputs.narrow(-1, 0, prefix);
  const torch::Tensor reward = inputs.select(-1, prefix).unsqueeze(-1);
  // argmin keeps the first of two equally near values, as nearest() does.
  const torch::Tensor cls = (reward - values_tensor_).abs().argmin(-1);
  const torch::Tensor acted = inputs.narrow(-1, obs_dim_, action_width_).abs().sum(-1, true) > 0;
  const torch::Tensor onehot = torch::one_hot(cls, classes()).to(inputs.scalar_type()) * acted;
  return torch::cat({kept, onehot}, -1);
}

void RewardOneHot::encode_rows(const float* x, int64_t rows, int64_t x_stride, float* out, int64_t out_stride) const {
  const int prefix = obs_dim_ + action_width_;
  for (int64_t r = 0; r < rows; ++r) {
    const float* in = x + r * x_stride;
    float* o = out + r * out_stride;
    std::memcpy(o, in, sizeof(float) * prefix);
    std::memset(o + prefix, 0, sizeof(float) * classes());
    bool acted = false;
    for (int j = obs_dim_; j < prefix; ++j) acted = acted || in[j] != 0.0F;
    if (acted) o[prefix + nearest(in[prefix])] = 1.0F;
  }
}

}  // namespace metarl
