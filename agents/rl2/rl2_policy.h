#pragma once
// RL² behind the BatchPolicy interface: acts without autograd, carrying the hidden state
// across steps; the network input is the VecEnv's input buffer, wrapped without a copy.
#include <string>

#include "metarl/vec_env.h"
#include "rl2/rl2.h"

namespace metarl {

class RL2Policy final : public BatchPolicy {
 public:
  RL2Policy(RL2Net net, uint64_t seed, const std::string& stream) : net_(std::move(net)), rng_(seed, stream, 0) {}
  std::string name() const override { return "rl2"; }
  void begin(const VecEnv& vec) override;
  void act(const VecEnv& vec, bool greedy, ActionBatch& actions) override;
  Rng& rng() { return rng_; }

 private:
  RL2Net net_;
  Rng rng_;
  torch::Tensor h_;
};

}  // namespace metarl
