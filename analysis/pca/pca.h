#pragma once
// Principal components (Eigen only) for the state-space pictures (method §5.5).
#include <Eigen/Dense>

namespace metarl {

struct Pca {
  Eigen::RowVectorXd mean;     // [d]
  Eigen::MatrixXd components;  // [d, k], orthonormal columns, by decreasing variance
  Eigen::VectorXd explained;   // [k]: fraction of the total variance per component
  Eigen::MatrixXd project(const Eigen::MatrixXd& x) const { return (x.rowwise() - mean) * components; }
};

// The first k principal components of the rows of x. Each component's sign makes its
// largest-magnitude loading positive, so a picture does not flip between runs. With fewer
// than k dimensions (or a constant direction) the missing components are zero.
Pca fit_pca(const Eigen::MatrixXd& x, int k);

}  // namespace metarl
