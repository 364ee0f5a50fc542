#pragma once
// Per-stream input embeddings (method §3.1, the authors' code): the network input
// x_t = (o_t, a_{t-1}, r_{t-1}) is split into its streams and each passes through its own
// Linear + ReLU layer before the RNN; the embeddings are concatenated. Raw concatenation
// makes a small reward difference (the oracle's 0.1·k) a small input difference; an
// embedding can spread it. Tasks without observations have two streams.
#include <torch/torch.h>

#include <vector>

#include "agents/policy/acting_step.h"
#include "agents/policy/reward_onehot.h"

namespace metarl {

class InputEmbeddingImpl : public torch::nn::Module {
 public:
  // Layout of x_t: obs_dim observation values, action_width action values, then the reward:
  // one value, or reward_width under agent.reward_input "onehot".
  InputEmbeddingImpl(int obs_dim, int action_width, int embed_dim, int reward_width = 1);
  torch::Tensor forward(const torch::Tensor& inputs);  // [..., D] -> [..., output_dim()]
  int output_dim() const { return static_cast<int>(layers_.size()) * embed_dim_; }
  std::vector<EmbeddingWeights> acting_weights() const;

 private:
  int embed_dim_;
  std::vector<int> offsets_, widths_;
  std::vector<torch::nn::Linear> layers_;
};
TORCH_MODULE(InputEmbedding);

// What the recurrent layer reads from x_t: the reward one-hot (if enabled), then the
// embeddings (if any) — the same in both agents' encoders.
torch::Tensor recurrent_input(const RewardOneHot& onehot, InputEmbedding& embedding, const torch::Tensor& inputs);

}  // namespace metarl
