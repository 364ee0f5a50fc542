#include <algorithm>
#include <cmath>
#include <optional>
#include <stdexcept>
#include <vector>

#include "agents/algorithms/policy_gradient.h"
#include "agents/ppo/ppo.h"

namespace metarl {
namespace {

// The value term of one row: adds its loss to `value` and returns the error whose gradient
// it takes (d/dV = -error, before the weights; 0 where the clipped error is constant).
double value_term(double v, double ret, double old_v, double clip, double w, double& value) {
  const double d = ret - v;
  if (clip > 0) {
    const double vc = old_v + std::clamp(v - old_v, -clip, clip), dc = ret - vc;
    if (dc * dc > d * d) {
      value += w * 0.5 * dc * dc;
      return std::abs(v - old_v) < clip ? dc : 0.0;
    }
  }
  value += w * 0.5 * d * d;
  return d;
}

}  // namespace

torch::Tensor action_log_probs(const torch::Tensor& logits, const torch::Tensor& actions,
                               const torch::Tensor& log_std) {
  const torch::Tensor lg = logits.detach().contiguous(), act = actions.contiguous();
  const int64_t K = lg.size(0), A = lg.size(1);
  torch::Tensor out = torch::empty({K}, torch::kDouble);
  double* o = out.data_ptr<double>();
  const float* z = lg.data_ptr<float>();
  if (log_std.defined()) {
    const torch::Tensor ls = log_std.detach().contiguous();
    const GaussianRows rows(ls.data_ptr<float>(), A);
    for (int64_t k = 0; k < K; ++k) o[k] = rows.log_prob(act.data_ptr<float>() + k * A, z + k * A);
  } else {
    std::vector<double> log_p(A);
    for (int64_t k = 0; k < K; ++k) {
      log_softmax_row(z + k * A, A, log_p.data());
      o[k] = log_p[act.data_ptr<int64_t>()[k]];
    }
  }
  return out;
}

PPOGradients ppo_gradients(const torch::Tensor& logits, const torch::Tensor& values, const torch::Tensor& actions,
                           const torch::Tensor& old_log_probs, const torch::Tensor& advantages,
                           const torch::Tensor& returns, const torch::Tensor& old_values, const PPOSettings& s,
                           const torch::Tensor& log_std) {
  if (!logits.is_contiguous() || !values.is_contiguous() || logits.scalar_type() != torch::kFloat ||
      old_log_probs.scalar_type() != torch::kDouble || advantages.scalar_type() != torch::kDouble)
    throw std::invalid_argument("ppo_gradients: contiguous float outputs and double log-probs/advantages expected");
  const int64_t K = logits.size(0), A = logits.size(1);
  const torch::Tensor act = actions.contiguous(), old_lp = old_log_probs.contiguous(), adv_t = advantages.contiguous();
  const torch::Tensor ret_t = returns.contiguous(), old_v_t = old_values.contiguous();
  const float *lg = logits.data_ptr<float>(), *v = values.data_ptr<float>(), *ret = ret_t.data_ptr<float>();
  const float* old_v = old_v_t.data_ptr<float>();
  const double *old = old_lp.data_ptr<double>(), *adv = adv_t.data_ptr<double>();
  PPOGradients g;
  g.logits = torch::zeros_like(logits);
  g.values = torch::zeros_like(values);
  float *gl = g.logits.data_ptr<float>(), *gv = g.values.data_ptr<float>();
  const double w = 1.0 / static_cast<double>(std::max<int64_t>(K, 1));
  const bool gaussian = log_std.defined();
  const torch::Tensor ls = gaussian ? log_std.detach().contiguous() : torch::Tensor();
  std::optional<GaussianRows> rows;
  if (gaussian) rows.emplace(ls.data_ptr<float>(), A);
  std::vector<double> d_log_s(A, 0.0), log_p(A);
  double policy = 0, value = 0, entropy = 0, kl = 0, clipped_rows = 0;
  for (int64_t k = 0; k < K; ++k) {
    // log pi(a) first (the ratio decides the row's weight), then the row's terms with it.
    const double h = gaussian ? rows->entropy() : log_softmax_row(lg + k * A, A, log_p.data());
    const double lp =
        gaussian ? rows->log_prob(act.data_ptr<float>() + k * A, lg + k * A) : log_p[act.data_ptr<int64_t>()[k]];
    const double log_r = lp - old[k], r = std::exp(log_r), a = adv[k];
    const bool outside = s.clip > 0 && (r > 1 + s.clip || r < 1 - s.clip);
    // The clipped term is the minimum (and constant in the weights) where the ratio has moved
    // past the clip in the advantage's direction.
    const bool clipped = s.clip > 0 && ((a > 0 && r > 1 + s.clip) || (a < 0 && r < 1 - s.clip));
    const double surrogate = clipped ? std::clamp(r, 1 - s.clip, 1 + s.clip) * a : r * a;
    const double coef = clipped ? 0.0 : r;  // d surrogate / d log pi(a), over A
    if (gaussian)
      rows->row(act.data_ptr<float>() + k * A, lg + k * A, w * a * coef, gl + k * A, d_log_s.data());
    else
      categorical_gradient(log_p.data(), A, act.data_ptr<int64_t>()[k], h, w * a * coef, s.entropy_coef * w,
                           gl + k * A);
    policy -= w * surrogate;
    entropy += w * h;
    kl += w * ((r - 1) - log_r);
    clipped_rows += outside ? w : 0.0;
    gv[k] = static_cast<float>(-s.value_coef * w * value_term(v[k], ret[k], old_v[k], s.value_clip, w, value));
  }
  if (gaussian) {
    double mass = 0;  // d entropy / d log sigma_d: the weights' sum, added as a2c_gradients does
    for (int64_t k = 0; k < K; ++k) mass += w;
    g.log_std = torch::empty_like(ls);
    rows->entropy_gradient(d_log_s, s.entropy_coef, mass, g.log_std.data_ptr<float>());
  }
  g.policy = policy;
  g.value = value;
  g.entropy = entropy;
  g.approx_kl = kl;
  g.clip_fraction = clipped_rows;
  g.total = policy + s.value_coef * value - s.entropy_coef * entropy;
  return g;
}

void lambda_returns(const float* rewards, const float* values, const int* lengths, const uint8_t* truncated, int T,
                    int N, double gamma, double lambda, bool bootstrap_truncation, float* returns) {
  for (int i = 0; i < N; ++i) {
    const int len = lengths[i];
    const double end =
        (bootstrap_truncation && truncated[i] && len <= T) ? values[static_cast<size_t>(len) * N + i] : 0.0;
    double G = end;
    for (int t = T - 1; t >= 0; --t) {
      const size_t k = static_cast<size_t>(t) * N + i;
      if (t >= len) {
        returns[k] = 0.0F;
        continue;
      }
      const double next_v = t + 1 < len ? static_cast<double>(values[k + N]) : end;
      G = rewards[k] + gamma * ((1 - lambda) * next_v + lambda * G);
      returns[k] = static_cast<float>(G);
    }
  }
}

}  // namespace metarl
