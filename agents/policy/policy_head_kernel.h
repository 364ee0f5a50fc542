#pragma once
// The policy MLP both kinds end in — z = tanh(x W_h^T + b_h), logits = z W_a^T + b_a,
// values = z W_c^T + b_c — as one autograd node with a hand-written backward over raw
// buffers and BLAS products: in the update, the same layers as six LibTorch ops forward and
// about fifteen backward, whose dispatch and allocations cost more than their arithmetic at
// the sizes the experiments use.
#include <torch/torch.h>

namespace metarl {

struct PolicyHeadWeights {
  torch::Tensor w_hidden, b_hidden, w_actor, b_actor, w_critic, b_critic;  // torch's Linear layouts
};

struct PolicyHeadOutput {
  torch::Tensor logits;  // [K, A]
  torch::Tensor values;  // [K]
};

inline PolicyHeadWeights policy_head_weights(const torch::nn::Linear& hidden, const torch::nn::Linear& actor,
                                             const torch::nn::Linear& critic) {
  return {hidden->weight, hidden->bias, actor->weight, actor->bias, critic->weight, critic->bias};
}

// The head over x [K, in]; the gradient reaches x where x requires it.
PolicyHeadOutput policy_head(const torch::Tensor& x, const PolicyHeadWeights& weights);

}  // namespace metarl
