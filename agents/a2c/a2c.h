#pragma once
// A2C (method §3.4): whole-episode n-step returns and the loss
//   -log pi(a_t) delta_t + 1/2 beta_V delta_t^2 - beta_e H(pi),  delta_t = R_t - V_t,
// each term averaged over the valid (unmasked) steps, delta constant in the policy term.
#include <torch/torch.h>

#include <cstdint>

namespace metarl {

// rewards: [T, N] (row-major, time first), already scaled; values: [T + 1, N], detached;
// lengths[i]: steps in env i's episode; truncated[i]: it was cut by a time limit that is not
// part of the task (a horizon that is part of it reports `terminated`, method §3.4).
// R_t = r_t + gamma R_{t+1}, with R_len = V_len if (bootstrap && truncated) else 0.
// Writes returns [T, N]; entries at t >= lengths[i] are 0.
void episode_returns(const float* rewards, const float* values, const int* lengths, const uint8_t* truncated, int T,
                     int N, double gamma, bool bootstrap_truncation, float* returns);

struct A2CLoss {
  torch::Tensor total;
  torch::Tensor policy;   // -mean log pi(a) * delta
  torch::Tensor value;    // mean 1/2 delta^2 (before beta_V)
  torch::Tensor entropy;  // mean H(pi)
};

// logits [T, N, A], values [T, N], actions [T, N] (int64), returns and mask [T, N].
// With `log_std` defined the policy is Gaussian: `logits` are the means, actions are
// [T, N, A] floats, and the entropy is that of the Gaussian.
A2CLoss a2c_loss(const torch::Tensor& logits, const torch::Tensor& values, const torch::Tensor& actions,
                 const torch::Tensor& returns, const torch::Tensor& mask, double value_coef, double entropy_coef,
                 const torch::Tensor& log_std = {});

// The same loss with its gradient written out, which is what the trainer runs: a2c_loss's
// autograd graph is ~20 small nodes whose per-op cost (not arithmetic) dominated a 64-unit
// update. Feed the gradients to torch::autograd::backward on the network's outputs.
struct A2CGradients {
  double total = 0, policy = 0, value = 0, entropy = 0;  // as A2CLoss's terms
  torch::Tensor logits, values, log_std;                 // d total / d each input (log_std: Gaussian only)
};

// Inputs as a2c_loss's, except that `logits` and `values` may have more rows than `steps`
// (the trainer's outputs include the bootstrap row): only the first `steps` rows enter the
// loss and the rest get zero gradient. logits/values must be contiguous float.
// `mean_over` > 0 divides the loss's masked sum by it instead of by the number of valid
// steps: the authors' code averages over every position of its [T, N] rollout, padding
// after an episode's end included (a2c.loss_mean "horizon"). `total` and the gradients are
// then that loss's; the three terms stay means over the valid steps (what the log shows).
A2CGradients a2c_gradients(const torch::Tensor& logits, const torch::Tensor& values, const torch::Tensor& actions,
                           const torch::Tensor& returns, const torch::Tensor& mask, int64_t steps, double value_coef,
                           double entropy_coef, const torch::Tensor& log_std = {}, double mean_over = 0);

}  // namespace metarl
