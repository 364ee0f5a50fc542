#pragma once
// Welch's two-sample t-test (unequal variances), two-sided, for comparisons across seeds.
#include <vector>

namespace metarl {

struct WelchResult {
  double t = 0, df = 0, p = 1;  // p is NaN when a sample has fewer than 2 values or no spread
};

WelchResult welch_t_test(const std::vector<double>& a, const std::vector<double>& b);

// The regularized incomplete beta function I_x(a, b), and Student's t two-sided tail
// P(|T| >= |t|) with `df` degrees of freedom (df may be fractional).
double regularized_incomplete_beta(double x, double a, double b);
double student_t_two_sided(double t, double df);

}  // namespace metarl
