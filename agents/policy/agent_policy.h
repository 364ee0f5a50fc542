#pragma once
// Any recurrent agent behind the BatchPolicy interface: acts without autograd, carrying the
// hidden state across steps; the network input is the VecEnv's input buffer, wrapped
// without a copy.
#include <string>

#include "metarl/vec_env.h"
#include "policy/recurrent_agent.h"

namespace metarl {

class AgentPolicy final : public BatchPolicy {
 public:
  AgentPolicy(RecurrentAgent net, std::string name, uint64_t seed, const std::string& stream)
      : net_(std::move(net)), name_(std::move(name)), rng_(seed, stream, 0) {}
  std::string name() const override { return name_; }
  void begin(const VecEnv& vec) override;
  void act(const VecEnv& vec, bool greedy, ActionBatch& actions) override;
  Rng& rng() { return rng_; }

 private:
  RecurrentAgent net_;
  std::string name_;
  Rng rng_;
  torch::Tensor h_;
};

}  // namespace metarl
