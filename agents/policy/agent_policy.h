#pragma once
// Any recurrent agent behind the BatchPolicy interface: acts without autograd, carrying the
// hidden state across steps; the network input is the VecEnv's input buffer, wrapped
// without a copy.
#include <string>
#include <vector>

#include "metarl/vec_env.h"
#include "policy/recurrent_agent.h"

namespace metarl {

class AgentPolicy final : public BatchPolicy {
 public:
  // Finished envs are left out of the forward once finished x H^2 reaches `compact_above`
  // (see act); the default is where that starts to pay.
  AgentPolicy(RecurrentAgent net, std::string name, uint64_t seed, const std::string& stream,
              int64_t compact_above = int64_t{1} << 19)
      : net_(std::move(net)), name_(std::move(name)), rng_(seed, stream, 0), compact_above_(compact_above) {}
  std::string name() const override { return name_; }
  void begin(const VecEnv& vec) override;
  void act(const VecEnv& vec, bool greedy, ActionBatch& actions) override;
  Rng& rng() { return rng_; }

 private:
  RecurrentAgent net_;
  std::string name_;
  Rng rng_;
  torch::Tensor h_;
  int64_t compact_above_;
  std::vector<int64_t> rows_, active_;  // reused every step: no allocation while acting
};

}  // namespace metarl
