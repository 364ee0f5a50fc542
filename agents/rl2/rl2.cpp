#include "agents/rl2/rl2.h"

#include "agents/policy/linear_kernel.h"
#include "agents/policy/policy_head_kernel.h"

namespace metarl {

RL2NetImpl::RL2NetImpl(const RL2Options& options)
    : options_(options),
      trunk_(*this, TrunkOptions{options.input_dim, options.obs_dim, options.action_width, options.hidden_size,
                                 options.cell, options.embed_dim, options.reward_onehot, options.init}) {
  bottleneck_ = register_module("bottleneck", torch::nn::Linear(options.hidden_size, options.bottleneck));
  hidden_ = register_module("hidden", torch::nn::Linear(options.bottleneck, options.mlp_hidden));
  actor_ = register_module("actor", torch::nn::Linear(options.mlp_hidden, options.num_actions));
  critic_ = register_module("critic", torch::nn::Linear(options.mlp_hidden, 1));
  for (auto* layer : {&bottleneck_, &hidden_, &actor_, &critic_}) init_linear(*layer, options.init);
  if (options.continuous)
    log_std_ = register_parameter("log_std", torch::full({options.num_actions}, options.init_log_std));
}

AgentOutput RL2NetImpl::forward(const torch::Tensor& inputs, const torch::Tensor& h0) {
  AgentOutput out;
  auto [seq, h_last] = trunk_.forward(inputs, h0);
  out.recurrent = seq;
  out.h_last = h_last;
  heads(out, inputs);
  return out;
}

AgentOutput RL2NetImpl::forward_packed(const torch::Tensor& inputs, const PackedSteps& steps,
                                       const torch::Tensor& states, bool /*encoder_graph: A2C trains it*/) {
  AgentOutput out;
  out.recurrent = trunk_.packed_states(inputs, steps, states);
  heads(out, inputs);
  return out;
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

ActingWeights RL2NetImpl::acting_weights() { return trunk_.acting_weights(bottleneck_, true, hidden_, actor_); }

}  // namespace metarl
