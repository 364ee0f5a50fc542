#pragma once
// The general path's acting step: the network's own forward over one step (T = 1), under
// InferenceMode, for a network whose recurrent layer the packed step does not run (an LSTM,
// or any LibTorch network a kind brings). Slower than the packed step (LibTorch's per-op cost
// at a few rows), and the same function of (x_t, state).
#include "agents/policy/acting_step.h"
#include "agents/policy/recurrent_agent.h"

namespace metarl {

class NetworkStep final : public AgentStep {
 public:
  explicit NetworkStep(RecurrentAgent net) : net_(std::move(net)) {}
  const Matrix& operator()(const Matrix& x, Matrix& h) override;
  const Matrix& gru_gates() const override { return no_gates_; }

 private:
  RecurrentAgent net_;
  Matrix out_, no_gates_;
};

// The acting step of `net`: the packed step where its trunk is packed, else NetworkStep.
std::unique_ptr<AgentStep> make_agent_step(const RecurrentAgent& net);

}  // namespace metarl
