#pragma once
// The policy-gradient and entropy terms of one row of a loss, with their gradient at the
// network's outputs written out: the one kernel A2C and PPO share. A row contributes
//   -g log pi(a) - c H(pi)
// where g is the row's weight times what multiplies log pi(a) (A2C: the return's error delta;
// PPO: the advantage times the ratio, or 0 where the clip holds it) and c = beta_e times the
// row's weight. Each function computes in double, in one fixed order, so that A2C and PPO
// (and PPO at one epoch, one minibatch, lambda 1, no clipping: A2C's update) give the same bits.
#include <cstdint>
#include <vector>

namespace metarl {

// log p_j of one row of A logits into log_p (max-shifted); returns the entropy H.
double log_softmax_row(const float* z, int64_t A, double* log_p);

// A softmax policy's row, from its log_softmax_row (log_p, H): writes the logits' gradient
// `grad` (A entries; d/dz_j of the row's terms).
void categorical_gradient(const double* log_p, int64_t A, int64_t taken, double h, double g, double c, float* grad);

// A diagonal Gaussian policy with a state-independent log-std: what every row shares.
class GaussianRows {
 public:
  GaussianRows(const float* log_std, int64_t A);
  double entropy() const { return entropy_; }  // of one step, summed over the dimensions
  // log N(a; mu, sigma) of one row.
  double log_prob(const float* a, const float* mu) const;
  // One row: returns log N(a; mu, sigma); writes the means' gradient `grad` (A entries) and
  // adds the log-std's policy term to d_log_std (A entries). The entropy's gradient at the
  // log-std is the same for every row: add -c per row (entropy_gradient).
  double row(const float* a, const float* mu, double g, float* grad, double* d_log_std) const;
  // Writes d total / d log_std: the rows' policy terms, minus beta_e times the rows' summed weight.
  void entropy_gradient(const std::vector<double>& d_log_std, double entropy_coef, double weight_sum,
                        float* grad) const;

 private:
  const float* log_s_;
  int64_t A_;
  std::vector<double> inv_s_;
  double entropy_ = 0;
};

}  // namespace metarl
