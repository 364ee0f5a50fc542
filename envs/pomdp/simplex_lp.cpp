#include "envs/pomdp/simplex_lp.h"

#include <cassert>
#include <vector>

namespace metarl {

LpResult maximize_lp(const Eigen::VectorXd& c, const Eigen::MatrixXd& A, const Eigen::VectorXd& b, int max_pivots) {
  const int m = static_cast<int>(A.rows()), n = static_cast<int>(A.cols());
  assert((b.array() >= 0).all());
  constexpr double kEps = 1e-12;
  // Rows 0..m-1: [A | b]; row m: [-c | objective]. Labels 0..n-1 are x, n..n+m-1 slacks.
  Eigen::MatrixXd t(m + 1, n + 1);
  t.topLeftCorner(m, n) = A;
  t.topRightCorner(m, 1) = b;
  t.bottomLeftCorner(1, n) = -c.transpose();
  t(m, n) = 0.0;
  std::vector<int> nonbasic(n), basic(m);
  for (int j = 0; j < n; ++j) nonbasic[j] = j;
  for (int i = 0; i < m; ++i) basic[i] = n + i;
  LpResult out;
  for (int pivots = 0;; ++pivots) {
    if (pivots >= max_pivots) {
      out.status = LpResult::Status::IterationLimit;
      break;
    }
    int col = -1;
    for (int j = 0; j < n; ++j)
      if (t(m, j) < -kEps && (col < 0 || nonbasic[j] < nonbasic[col])) col = j;
    if (col < 0) break;  // optimal
    int row = -1;
    double best = 0.0;
    for (int i = 0; i < m; ++i) {
      if (t(i, col) <= kEps) continue;
      const double ratio = t(i, n) / t(i, col);
      if (row < 0 || ratio < best - kEps || (ratio <= best + kEps && basic[i] < basic[row])) {
        row = i;
        best = ratio;
      }
    }
    if (row < 0) {
      out.status = LpResult::Status::Unbounded;
      return out;
    }
    const double p = t(row, col);
    const Eigen::RowVectorXd pivot_row = t.row(row) / p;
    const Eigen::VectorXd pivot_col = t.col(col);
    t.noalias() -= pivot_col * pivot_row;
    t.row(row) = pivot_row;
    t.col(col) = -pivot_col / p;
    t(row, col) = 1.0 / p;
    std::swap(basic[row], nonbasic[col]);
  }
  out.value = t(m, n);
  out.x = Eigen::VectorXd::Zero(n);
  for (int i = 0; i < m; ++i)
    if (basic[i] < n) out.x(basic[i]) = t(i, n);
  return out;
}

}  // namespace metarl
