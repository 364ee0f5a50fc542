#include "analysis/pca/pca.h"

#include "core/error.h"

namespace metarl {

Pca fit_pca(const Eigen::MatrixXd& x, int k) {
  if (x.rows() < 1 || x.cols() < 1 || k < 1) throw Error("PCA: need a non-empty matrix and k >= 1");
  Pca p;
  p.mean = x.colwise().mean();
  const Eigen::MatrixXd centred = x.rowwise() - p.mean;
  const Eigen::MatrixXd cov = centred.transpose() * centred / static_cast<double>(x.rows());
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(cov);
  const Eigen::Index d = x.cols();
  const double total = cov.trace();
  p.components = Eigen::MatrixXd::Zero(d, k);
  p.explained = Eigen::VectorXd::Zero(k);
  // Eigenvalues come in increasing order.
  for (int c = 0; c < k && c < d; ++c) {
    const Eigen::Index idx = d - 1 - c;
    const double value = std::max(eig.eigenvalues()(idx), 0.0);
    if (value <= 1e-14 * std::max(total, 1e-300)) break;
    Eigen::VectorXd v = eig.eigenvectors().col(idx);
    Eigen::Index arg = 0;
    v.cwiseAbs().maxCoeff(&arg);
    if (v(arg) < 0) v = -v;
    p.components.col(c) = v;
    p.explained(c) = total > 0 ? value / total : 0;
  }
  return p;
}

}  // namespace metarl
