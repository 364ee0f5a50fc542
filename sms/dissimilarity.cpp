#include "sms/dissimilarity.h"

#include <cmath>
#include <limits>

#include "core/error.h"

namespace metarl {

StateDissimilarity state_dissimilarity(const Eigen::MatrixXf& predicted, const Eigen::MatrixXf& target) {
  if (predicted.rows() != target.rows() || predicted.cols() != target.cols() || target.size() == 0)
    throw Error("state dissimilarity: predicted " + std::to_string(predicted.rows()) + " x " +
                std::to_string(predicted.cols()) + " against target " + std::to_string(target.rows()) + " x " +
                std::to_string(target.cols()));
  // In double: sums over ~1e5 steps.
  const Eigen::MatrixXd y = target.cast<double>();
  const Eigen::MatrixXd err = predicted.cast<double>() - y;
  const Eigen::RowVectorXd mean = y.colwise().mean();
  const double spread = (y.rowwise() - mean).squaredNorm();
  StateDissimilarity d;
  d.mse = err.squaredNorm() / static_cast<double>(err.size());
  d.normalized = spread > 0 ? err.squaredNorm() / spread : std::numeric_limits<double>::quiet_NaN();
  return d;
}

OutputDissimilarity output_dissimilarity(const ReferenceSet& ref, const MachineActions& target,
                                         const MachineActions& mapped) {
  const ActionSpace& space = ref.spec.action;
  const int steps = ref.steps();
  const bool sizes_ok =
      space.discrete ? static_cast<int>(target.index.size()) == steps && static_cast<int>(mapped.index.size()) == steps
                     : target.values.rows() == steps && mapped.values.rows() == steps &&
                           target.values.cols() == space.dim() && mapped.values.cols() == space.dim();
  if (!sizes_ok || steps == 0)
    throw Error("output dissimilarity: actions do not cover the " + std::to_string(steps) + " reference steps");
  double total = 0;
  int differ = 0;
  for (int r = 0; r < steps; ++r) {
    const Env& env = *ref.envs[r];
    if (space.discrete) {
      const int a = target.index[r], b = mapped.index[r];
      if (a != b) {
        ++differ;
        total += std::abs(env.expected_reward(Action{a, nullptr}) - env.expected_reward(Action{b, nullptr}));
      }
      continue;
    }
    const Eigen::RowVectorXf a = target.values.row(r), b = mapped.values.row(r);
    bool d = false;
    for (int k = 0; k < space.dim(); ++k)
      d = d || std::abs(a(k) - b(k)) > kBoxActionTolerance * (space.high[k] - space.low[k]);
    differ += d ? 1 : 0;
    total += std::abs(env.expected_reward(Action{0, a.data()}) - env.expected_reward(Action{0, b.data()}));
  }
  return {total / steps, static_cast<double>(differ) / steps};
}

}  // namespace metarl
