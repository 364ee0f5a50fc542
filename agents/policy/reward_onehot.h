#pragma once
// agent.reward_input "onehot": the network reads r_{t-1} as a one-hot of the task's finite set
// of reward values instead of one raw number. On the oracle bandit the oracle's 0.1·k and an
// arm's 1 or 5 are otherwise one input column, so telling k = 3 from k = 4 is a fine
// regression for the first layer; as classes they are as far apart as any two rewards.
// x_t = (o_t, a_{t-1}, r_{t-1}) becomes (o_t, a_{t-1}, onehot(r_{t-1})); at t = 0, where no
// action was taken (its one-hot is all zero), the reward's one-hot is all zero too. A reward
// belongs to the nearest value (as the VAE's reward targets). The environments, the VAE's
// targets and the analysis keep the raw x_t: this is how the network reads it.
#include <torch/torch.h>

#include <vector>

#include "envs/common/env.h"

namespace metarl {

class RewardOneHot {
 public:
  RewardOneHot() = default;  // off: the network reads x_t as is
  // x_t's layout: obs_dim observation values, action_width action values, one reward.
  RewardOneHot(int obs_dim, int action_width, std::vector<float> values);
  bool enabled() const { return !values_.empty(); }
  int classes() const { return static_cast<int>(values_.size()); }
  // Width of the encoded input (input_dim when off).
  int output_dim(int input_dim) const { return enabled() ? input_dim - 1 + classes() : input_dim; }
  // [..., D] -> [..., D - 1 + K]; no gradient flows to the inputs (they are data).
  torch::Tensor encode(const torch::Tensor& inputs) const;
  // The same for `rows` row-major rows of x (stride x_stride) into out (stride out_stride).
  void encode_rows(const float* x, int64_t rows, int64_t x_stride, float* out, int64_t out_stride) const;

 private:
  int nearest(float reward) const;
  int obs_dim_ = 0, action_width_ = 0;
  std::vector<float> values_;
  torch::Tensor values_tensor_;
};

// The one-hot of a task's rewards; throws unless its rewards are a finite set (Bernoulli or
// categorical likelihood) and its actions discrete.
RewardOneHot reward_onehot_for(const TaskSpec& spec);

}  // namespace metarl
