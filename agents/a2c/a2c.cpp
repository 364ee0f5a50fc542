#include "a2c/a2c.h"

#include <cmath>

namespace metarl {

void episode_returns(const float* rewards, const float* values, const int* lengths, const uint8_t* truncated, int T,
                     int N, double gamma, bool bootstrap_truncation, float* returns) {
  for (int i = 0; i < N; ++i) {
    const int len = lengths[i];
    double R = (bootstrap_truncation && truncated[i] && len <= T) ? values[static_cast<size_t>(len) * N + i] : 0.0;
    for (int t = T - 1; t >= 0; --t) {
      const size_t k = static_cast<size_t>(t) * N + i;
      if (t >= len) {
        returns[k] = 0.0F;
        continue;
      }
      R = rewards[k] + gamma * R;
      returns[k] = static_cast<float>(R);
    }
  }
}

A2CLoss a2c_loss(const torch::Tensor& logits, const torch::Tensor& values, const torch::Tensor& actions,
                 const torch::Tensor& returns, const torch::Tensor& mask, double value_coef, double entropy_coef,
                 const torch::Tensor& log_std) {
  const torch::Tensor count = mask.sum().clamp_min(1.0);
  torch::Tensor log_pi_a, entropy;
  if (log_std.defined()) {
    // Diagonal Gaussian: log N(a; mu, sigma) summed over action dimensions.
    const double half_log_2pi = 0.5 * std::log(2.0 * M_PI);
    const torch::Tensor z = (actions - logits) * torch::exp(-log_std);
    log_pi_a = (-0.5 * z.pow(2) - log_std - half_log_2pi).sum(-1);
    entropy = (0.5 + half_log_2pi + log_std).sum().expand_as(values);
  } else {
    const torch::Tensor log_probs = torch::log_softmax(logits, -1);
    log_pi_a = log_probs.gather(-1, actions.unsqueeze(-1)).squeeze(-1);
    entropy = -(log_probs.exp() * log_probs).sum(-1);
  }
  const torch::Tensor delta = returns - values;
  A2CLoss loss;
  loss.policy = -(log_pi_a * delta.detach() * mask).sum() / count;
  loss.value = (0.5 * delta.pow(2) * mask).sum() / count;
  loss.entropy = (entropy * mask).sum() / count;
  loss.total = loss.policy + value_coef * loss.value - entropy_coef * loss.entropy;
  return loss;
}

}  // namespace metarl
