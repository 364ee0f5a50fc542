#pragma once
// PPO (train.algorithm "ppo"; Schulman et al. 2017, as VariBAD and garage's RL2PPO train
// recurrent meta-RL agents): the clipped surrogate with optional value clipping on
// GAE(lambda) advantages, several epochs over minibatches of whole episodes, each replayed
// from its start. Like a2c_gradients, the loss's gradient at the network's outputs is written
// out; with one epoch, one minibatch, lambda = 1 and no clipping the update is A2C's, bit for
// bit.
#include <torch/torch.h>

#include <cstdint>

namespace metarl {

// The lambda-returns G_t = r_t + gamma ((1 - lambda) V(x_{t+1}) + lambda G_{t+1}), so that
// G_t - V(x_t) is GAE(lambda)'s advantage. `values` [T + 1, N]: V(x_t) for t < len, and at
// row len the bootstrap V(x_len) of an episode cut by a time limit (used only when
// `bootstrap_truncation` and truncated[i]); past an episode's end the next value is 0. At
// lambda = 1 these are episode_returns' returns, bit for bit. Writes [T, N]; 0 past the end.
void lambda_returns(const float* rewards, const float* values, const int* lengths, const uint8_t* truncated, int T,
                    int N, double gamma, double lambda, bool bootstrap_truncation, float* returns);

// log pi(a_k) of each row k, as ppo_gradients computes it: logits [K, A] (Gaussian: the
// means, with log_std [A] defined), actions [K] int64 or [K, A] float. Returns [K] double.
torch::Tensor action_log_probs(const torch::Tensor& logits, const torch::Tensor& actions,
                               const torch::Tensor& log_std = {});

struct PPOSettings {
  double clip = 0.2;        // 0: the plain surrogate r A
  double value_clip = 0;    // 0: the plain squared error
  double value_coef = 0.5;  // beta_V
  double entropy_coef = 0;  // beta_e
};

struct PPOGradients {
  double total = 0, policy = 0, value = 0, entropy = 0;  // policy: -mean min(r A, clip(r) A)
  double approx_kl = 0;                                  // mean (r - 1) - log r, an estimate of KL(old || new)
  double clip_fraction = 0;                              // rows whose ratio is outside [1 - clip, 1 + clip]
  torch::Tensor logits, values, log_std;                 // d total / d each input
};

// The loss over K rows, each weighted 1/K:
//   -min(r A, clip(r, 1 - eps, 1 + eps) A) + 1/2 beta_V max((V - R)^2, (V_clip - R)^2) - beta_e H,
// r = exp(log pi(a) - old_log_probs). logits [K, A] and values [K] contiguous float;
// old_log_probs and advantages [K] double; returns and old_values [K] float.
PPOGradients ppo_gradients(const torch::Tensor& logits, const torch::Tensor& values, const torch::Tensor& actions,
                           const torch::Tensor& old_log_probs, const torch::Tensor& advantages,
                           const torch::Tensor& returns, const torch::Tensor& old_values, const PPOSettings& settings,
                           const torch::Tensor& log_std = {});

}  // namespace metarl
