#include "agents/a2c/a2c.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <vector>

#include "agents/algorithms/policy_gradient.h"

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

A2CGradients a2c_gradients(const torch::Tensor& logits, const torch::Tensor& values, const torch::Tensor& actions,
                           const torch::Tensor& returns, const torch::Tensor& mask, int64_t steps, double value_coef,
                           double entropy_coef, const torch::Tensor& log_std, double mean_over) {
  if (mean_over < 0) throw std::invalid_argument("a2c_gradients: mean_over must be >= 0");
  if (!logits.is_contiguous() || !values.is_contiguous() || logits.scalar_type() != torch::kFloat ||
      values.scalar_type() != torch::kFloat || logits.size(0) < steps || values.size(0) < steps)
    throw std::invalid_argument("a2c_gradients: logits and values must be contiguous float with >= steps rows");
  const bool gaussian = log_std.defined();
  const int64_t N = values.size(1), A = logits.size(2), K = steps * N;
  // The first `steps` rows of returns, mask and actions, contiguous (no copy when they are).
  const torch::Tensor R = returns.narrow(0, 0, steps).contiguous(), M = mask.narrow(0, 0, steps).contiguous();
  const torch::Tensor act = actions.narrow(0, 0, steps).contiguous();
  const float* lg = logits.data_ptr<float>();
  const float* v = values.data_ptr<float>();
  const float* ret = R.data_ptr<float>();
  const float* m = M.data_ptr<float>();
  A2CGradients g;
  g.logits = torch::zeros_like(logits, torch::MemoryFormat::Contiguous);
  g.values = torch::zeros_like(values, torch::MemoryFormat::Contiguous);
  float* gl = g.logits.data_ptr<float>();
  float* gv = g.values.data_ptr<float>();
  double count = 0;
  for (int64_t k = 0; k < K; ++k) count += m[k];
  count = std::max(count, 1.0);
  double policy = 0, value = 0, entropy = 0;
  if (gaussian) {
    const float* a = act.data_ptr<float>();
    const torch::Tensor ls = log_std.detach().contiguous();
    const GaussianRows rows(ls.data_ptr<float>(), A);
    std::vector<double> d_log_s(A, 0.0);
    for (int64_t k = 0; k < K; ++k) {
      if (m[k] == 0) continue;
      const double w = m[k] / count, delta = static_cast<double>(ret[k]) - v[k];
      const double log_pi = rows.row(a + k * A, lg + k * A, w * delta, gl + k * A, d_log_s.data());
      policy -= w * log_pi * delta;
      value += w * 0.5 * delta * delta;
      entropy += w * rows.entropy();
      gv[k] = static_cast<float>(-value_coef * w * delta);
    }
    double mass = 0;  // d entropy / d log sigma_d = sum of the weights
    for (int64_t k = 0; k < K; ++k) mass += m[k] / count;
    g.log_std = torch::empty_like(ls);
    rows.entropy_gradient(d_log_s, entropy_coef, mass, g.log_std.data_ptr<float>());
  } else {
    const int64_t* a = act.data_ptr<int64_t>();
    std::vector<double> log_p(A);
    for (int64_t k = 0; k < K; ++k) {
      if (m[k] == 0) continue;
      const double w = m[k] / count, delta = static_cast<double>(ret[k]) - v[k];
      const double h = log_softmax_row(lg + k * A, A, log_p.data());
      categorical_gradient(log_p.data(), A, a[k], h, w * delta, entropy_coef * w, gl + k * A);
      policy -= w * log_p[a[k]] * delta;
      value += w * 0.5 * delta * delta;
      entropy += w * h;
      gv[k] = static_cast<float>(-value_coef * w * delta);
    }
  }
  g.policy = policy;
  g.value = value;
  g.entropy = entropy;
  g.total = policy + value_coef * value - entropy_coef * entropy;
  if (mean_over > 0) {  // the same sums over another denominator; the terms stay per valid step
    const double f = count / mean_over;
    g.total *= f;
    g.logits.mul_(f);
    g.values.mul_(f);
    if (g.log_std.defined()) g.log_std.mul_(f);
  }
  return g;
}

}  // namespace metarl
