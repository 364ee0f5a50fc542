#include "rl2/rl2.h"

#include "policy/linear_kernel.h"
#include "policy/policy_head_kernel.h"
#include "recurrence/packed_recurrence.h"

namespace metarl {

RL2NetImpl::RL2NetImpl(const RL2Options& options) : options_(options) {
  int rnn_input = options.reward_onehot.output_dim(options.input_dim);
  if (options.embed_dim > 0) {
    embedding_ = register_module("embedding",
                                 InputEmbedding(options.obs_dim, options.action_width, options.embed_dim,
                                                options.reward_onehot.enabled() ? options.reward_onehot.classes() : 1));
    rnn_input = embedding_->output_dim();
  }
  if (options.gru) {
    gru_ = register_module("rnn", torch::nn::GRU(torch::nn::GRUOptions(rnn_input, options.hidden_size)));
    init_recurrent(*gru_, options.init);
  } else {
    rnn_ = register_module(
        "rnn", torch::nn::RNN(torch::nn::RNNOptions(rnn_input, options.hidden_size).nonlinearity(torch::kTanh)));
    init_recurrent(*rnn_, options.init);
  }
  bottleneck_ = register_module("bottleneck", torch::nn::Linear(options.hidden_size, options.bottleneck));
  hidden_ = register_module("hidden", torch::nn::Linear(options.bottleneck, options.mlp_hidden));
  actor_ = register_module("actor", torch::nn::Linear(options.mlp_hidden, options.num_actions));
  critic_ = register_module("critic", torch::nn::Linear(options.mlp_hidden, 1));
  for (auto* layer : {&bottleneck_, &hidden_, &actor_, &critic_}) init_linear(*layer, options.init);
  if (options.continuous)
    log_std_ = register_parameter("log_std", torch::full({options.num_actions}, options.init_log_std));
}

torch::Tensor RL2NetImpl::initial_state(int64_t batch) const { return torch::zeros({1, batch, options_.hidden_size}); }

AgentOutput RL2NetImpl::forward(const torch::Tensor& inputs, const torch::Tensor& h0) {
  AgentOutput out;
  const torch::Tensor x = recurrent_input(options_.reward_onehot, embedding_, inputs);
  auto [seq, h_last] = options_.gru ? gru_->forward(x, h0) : rnn_->forward(x, h0);
  out.recurrent = seq;
  out.h_last = h_last;
  heads(out, inputs);
  return out;
}

AgentOutput RL2NetImpl::forward_packed(const torch::Tensor& inputs, const PackedSteps& steps,
                                       const torch::Tensor& states, bool /*encoder_graph: A2C trains it*/) {
  AgentOutput out;
  out.recurrent = packed_states(inputs, steps, states);
  heads(out, inputs);
  return out;
}

torch::Tensor RL2NetImpl::packed_states(const torch::Tensor& inputs, const PackedSteps& steps,
                                        const torch::Tensor& states) {
  torch::nn::Module& recurrent = options_.gru ? static_cast<torch::nn::Module&>(*gru_) : *rnn_;
  return packed_states_from_zero(recurrent, options_.gru, recurrent_input(options_.reward_onehot, embedding_, inputs),
                                 steps, states);
}

void RL2NetImpl::heads(AgentOutput& out, const torch::Tensor& /*inputs*/) {
  if (out.recurrent.dim() == 2) {  // packed rows (the update): nodes with their own backward
    out.bottleneck = torch::tanh(linear_rows_node(out.recurrent, bottleneck_->weight, bottleneck_->bias));
    const PolicyHeadOutput head = policy_head(out.bottleneck, policy_head_weights(hidden_, actor_, critic_));
    out.logits = head.logits;
    out.values = head.values;
    return;
  }
  out.bottleneck = torch::tanh(bottleneck_->forward(out.recurrent));
  const torch::Tensor z = torch::tanh(hidden_->forward(out.bottleneck));
  out.logits = actor_->forward(z);
  out.values = critic_->forward(z).squeeze(-1);
}

torch::Tensor RL2NetImpl::policy_from_bottleneck(const torch::Tensor& bottleneck, const torch::Tensor& /*inputs*/) {
  return actor_->forward(torch::tanh(hidden_->forward(bottleneck)));
}

torch::Tensor RL2NetImpl::policy_from_recurrent(const torch::Tensor& recurrent, const torch::Tensor& inputs) {
  return policy_from_bottleneck(torch::tanh(bottleneck_->forward(recurrent)), inputs);
}

ActingWeights RL2NetImpl::acting_weights() {
  torch::nn::Module& recurrent = options_.gru ? static_cast<torch::nn::Module&>(*gru_) : *rnn_;
  ActingWeights w = acting_weights_of(recurrent, options_.gru, bottleneck_, true, hidden_, actor_);
  if (embedding_) w.embedding = embedding_->acting_weights();
  w.reward_onehot = options_.reward_onehot;
  return w;
}

}  // namespace metarl
