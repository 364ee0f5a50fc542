#include "agents/algorithms/policy_gradient.h"

#include <algorithm>
#include <cmath>

namespace metarl {
namespace {
const double kHalfLog2Pi = 0.5 * std::log(2.0 * M_PI);
}  // namespace

double log_softmax_row(const float* z, int64_t A, double* log_p) {
  double top = z[0];
  for (int64_t j = 1; j < A; ++j) top = std::max(top, static_cast<double>(z[j]));
  double sum = 0;
  for (int64_t j = 0; j < A; ++j) sum += std::exp(z[j] - top);
  const double log_sum = top + std::log(sum);
  double h = 0;
  for (int64_t j = 0; j < A; ++j) {
    log_p[j] = z[j] - log_sum;
    h -= std::exp(log_p[j]) * log_p[j];
  }
  return h;
}

void categorical_gradient(const double* log_p, int64_t A, int64_t taken, double h, double g, double c, float* grad) {
  // d(-log p_a)/dz_j = p_j - [j = a];  dH/dz_j = -p_j (log p_j + H).
  for (int64_t j = 0; j < A; ++j) {
    const double p = std::exp(log_p[j]);
    grad[j] = static_cast<float>(g * (p - (j == taken ? 1.0 : 0.0)) + c * p * (log_p[j] + h));
  }
}

GaussianRows::GaussianRows(const float* log_std, int64_t A) : log_s_(log_std), A_(A), inv_s_(A) {
  for (int64_t d = 0; d < A; ++d) {
    inv_s_[d] = std::exp(-static_cast<double>(log_std[d]));
    entropy_ += 0.5 + kHalfLog2Pi + log_std[d];
  }
}

double GaussianRows::log_prob(const float* a, const float* mu) const {
  double log_pi = 0;
  for (int64_t d = 0; d < A_; ++d) {
    const double z = (static_cast<double>(a[d]) - mu[d]) * inv_s_[d];
    log_pi += -0.5 * z * z - log_s_[d] - kHalfLog2Pi;
  }
  return log_pi;
}

double GaussianRows::row(const float* a, const float* mu, double g, float* grad, double* d_log_std) const {
  double log_pi = 0;
  const double minus_g = -g;
  for (int64_t d = 0; d < A_; ++d) {
    const double z = (static_cast<double>(a[d]) - mu[d]) * inv_s_[d];
    log_pi += -0.5 * z * z - log_s_[d] - kHalfLog2Pi;
    grad[d] = static_cast<float>(minus_g * z * inv_s_[d]);  // d log N / d mu = z / sigma
    d_log_std[d] += minus_g * (z * z - 1.0);                // d log N / d log sigma = z^2 - 1
  }
  return log_pi;
}

void GaussianRows::entropy_gradient(const std::vector<double>& d_log_std, double entropy_coef, double weight_sum,
                                    float* grad) const {
  for (int64_t d = 0; d < A_; ++d) grad[d] = static_cast<float>(d_log_std[d] - entropy_coef * weight_sum);
}

}  // namespace metarl
