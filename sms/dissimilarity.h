#pragma once
// The two dissimilarities of the state machine simulation (method §4.4-4.5), on test steps.
#include <Eigen/Dense>

#include "sms/reference.h"

namespace metarl {

struct StateDissimilarity {
  double normalized = 0;  // D_s = sum ||y_hat - y||^2 / sum ||y - y_bar||^2 (NaN if y is constant)
  double mse = 0;         // raw mean squared error per entry, for comparison with the paper
};
StateDissimilarity state_dissimilarity(const Eigen::MatrixXf& predicted, const Eigen::MatrixXf& target);

struct OutputDissimilarity {
  double D_o = 0;           // mean |E[r | s_t, a_target] - E[r | s_t, a_mapped]|, raw reward units
  double disagreement = 0;  // fraction of steps whose actions differ
};
// Box actions "differ" when some dimension differs by more than this fraction of its range.
constexpr double kBoxActionTolerance = 0.05;
OutputDissimilarity output_dissimilarity(const ReferenceSet& ref, const MachineActions& target,
                                         const MachineActions& mapped);

}  // namespace metarl
