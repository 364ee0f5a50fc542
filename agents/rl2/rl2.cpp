#include "rl2/rl2.h"

namespace metarl {

RL2NetImpl::RL2NetImpl(const RL2Options& options) : options_(options) {
  if (options.gru) {
    gru_ = register_module("rnn", torch::nn::GRU(torch::nn::GRUOptions(options.input_dim, options.hidden_size)));
  } else {
    rnn_ = register_module(
        "rnn",
        torch::nn::RNN(torch::nn::RNNOptions(options.input_dim, options.hidden_size).nonlinearity(torch::kTanh)));
  }
  bottleneck_ = register_module("bottleneck", torch::nn::Linear(options.hidden_size, options.bottleneck));
  hidden_ = register_module("hidden", torch::nn::Linear(options.bottleneck, options.mlp_hidden));
  actor_ = register_module("actor", torch::nn::Linear(options.mlp_hidden, options.num_actions));
  critic_ = register_module("critic", torch::nn::Linear(options.mlp_hidden, 1));
  if (options.continuous)
    log_std_ = register_parameter("log_std", torch::full({options.num_actions}, options.init_log_std));
}

torch::Tensor RL2NetImpl::initial_state(int64_t batch) const { return torch::zeros({1, batch, options_.hidden_size}); }

AgentOutput RL2NetImpl::forward(const torch::Tensor& inputs, const torch::Tensor& h0) {
  AgentOutput out;
  auto [seq, h_last] = options_.gru ? gru_->forward(inputs, h0) : rnn_->forward(inputs, h0);
  out.recurrent = seq;
  out.h_last = h_last;
  out.bottleneck = torch::tanh(bottleneck_->forward(seq));
  const torch::Tensor z = torch::tanh(hidden_->forward(out.bottleneck));
  out.logits = actor_->forward(z);
  out.values = critic_->forward(z).squeeze(-1);
  return out;
}

torch::Tensor RL2NetImpl::policy_from_bottleneck(const torch::Tensor& bottleneck) {
  return actor_->forward(torch::tanh(hidden_->forward(bottleneck)));
}

torch::Tensor RL2NetImpl::policy_from_recurrent(const torch::Tensor& recurrent) {
  return policy_from_bottleneck(torch::tanh(bottleneck_->forward(recurrent)));
}

ActingWeights RL2NetImpl::acting_weights() {
  torch::nn::Module& recurrent = options_.gru ? static_cast<torch::nn::Module&>(*gru_) : *rnn_;
  return acting_weights_of(recurrent, options_.gru, bottleneck_, true, hidden_, actor_);
}

}  // namespace metarl
