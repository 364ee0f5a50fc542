#include "agents/policy/network_step.h"

namespace metarl {

const AgentStep::Matrix& NetworkStep::operator()(const Matrix& x, Matrix& h) {
  c10::InferenceMode inference;
  const int64_t m = x.rows();
  // Eigen's row-major [m, D] is torch's [1, m, D] as it lies in memory; from_blob copies nothing.
  const torch::Tensor inputs = torch::from_blob(const_cast<float*>(x.data()), {1, m, x.cols()});
  const torch::Tensor state = torch::from_blob(h.data(), {1, m, h.cols()});
  const AgentOutput o = net_->forward(inputs, state);
  const torch::Tensor next = o.h_last.contiguous(), logits = o.logits.reshape({m, -1}).contiguous();
  h = Eigen::Map<const Matrix>(next.data_ptr<float>(), m, h.cols());
  out_ = Eigen::Map<const Matrix>(logits.data_ptr<float>(), m, logits.size(1));
  return out_;
}

std::unique_ptr<AgentStep> make_agent_step(const RecurrentAgent& net) {
  if (net->packed()) return std::make_unique<ActingStep>(net->acting_weights());
  return std::make_unique<NetworkStep>(net);
}

}  // namespace metarl
