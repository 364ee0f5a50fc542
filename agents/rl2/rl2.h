#pragma once
// RL² (SPEC §3.2): RNN (tanh, or GRU) -> bottleneck (tanh) -> hidden (tanh) -> actor and
// critic heads. One forward over a whole [T, N, input] sequence serves both acting (T = 1,
// carrying the hidden state) and the update (whole stored episodes through the fused RNN).
#include <torch/torch.h>

namespace metarl {

struct RL2Options {
  int input_dim = 0;
  int num_actions = 0;      // discrete: number of actions; continuous: action dimension
  bool continuous = false;  // Gaussian policy with a state-independent log-std
  double init_log_std = -0.5;
  int hidden_size = 64;
  int bottleneck = 4;
  int mlp_hidden = 32;
  bool gru = false;
};

struct RL2Output {
  torch::Tensor logits;      // [T, N, A]: action logits, or the Gaussian means (continuous)
  torch::Tensor values;      // [T, N]
  torch::Tensor bottleneck;  // [T, N, B] after tanh
  torch::Tensor recurrent;   // [T, N, H]
  torch::Tensor h_last;      // [1, N, H]
};

class RL2NetImpl : public torch::nn::Module {
 public:
  explicit RL2NetImpl(const RL2Options& options);
  RL2Output forward(const torch::Tensor& inputs, const torch::Tensor& h0);
  torch::Tensor initial_state(int64_t batch) const;
  const RL2Options& options() const { return options_; }
  torch::Tensor log_std() const { return log_std_; }  // [A], continuous only

 private:
  RL2Options options_;
  torch::nn::RNN rnn_{nullptr};
  torch::nn::GRU gru_{nullptr};
  torch::nn::Linear bottleneck_{nullptr}, hidden_{nullptr}, actor_{nullptr}, critic_{nullptr};
  torch::Tensor log_std_;
};
TORCH_MODULE(RL2Net);

}  // namespace metarl
