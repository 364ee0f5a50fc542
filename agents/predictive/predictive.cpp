#include "agents/predictive/predictive.h"

#include "agents/policy/linear_kernel.h"
#include "agents/policy/policy_head_kernel.h"

namespace metarl {

int decoder_outputs(Likelihood likelihood, int classes_or_dim) {
  switch (likelihood) {
    case Likelihood::Bernoulli:
      return 1;
    case Likelihood::Categorical:
    case Likelihood::Gaussian:
      return classes_or_dim;
    case Likelihood::None:
      return 0;
  }
  return 0;
}

namespace {
torch::nn::Sequential make_decoder(int in, int hidden, int out) {
  // Each Linear draws its initial weights when it is constructed, and the order in which a
  // call's arguments are evaluated is unspecified (GCC: right to left, clang: left to right),
  // so they are constructed one statement each: the output layer first, as every run so far
  // (built by GCC) drew them.
  torch::nn::Linear output(hidden, out);
  torch::nn::Linear input(in, hidden);
  return torch::nn::Sequential(input, torch::nn::ReLU(), output);
}
}  // namespace

PredictiveNetImpl::PredictiveNetImpl(const PredictiveOptions& o)
    : options_(o),
      trunk_(*this, TrunkOptions{o.input_dim, o.obs_dim, o.action_width, o.hidden_size, o.cell, o.embed_dim,
                                 o.reward_onehot, o.init}) {
  bottleneck_ = register_module("bottleneck", torch::nn::Linear(o.hidden_size, 2 * o.latent));
  hidden_ = register_module("hidden", torch::nn::Linear(2 * o.latent + policy_obs_dim(), o.mlp_hidden));
  actor_ = register_module("actor", torch::nn::Linear(o.mlp_hidden, o.num_actions));
  critic_ = register_module("critic", torch::nn::Linear(o.mlp_hidden, 1));
  for (auto* layer : {&bottleneck_, &hidden_, &actor_, &critic_}) init_linear(*layer, o.init);
  if (o.continuous) log_std_ = register_parameter("log_std", torch::full({o.num_actions}, o.init_log_std));
  const int reward_out =
      decoder_outputs(o.reward_likelihood, o.reward_likelihood == Likelihood::Categorical ? o.reward_classes : 1);
  reward_decoder_ = register_module(
      "reward_decoder", o.reward_per_action ? make_decoder(o.latent, o.decoder_hidden, o.num_actions * reward_out)
                                            : make_decoder(o.latent + o.action_width, o.decoder_hidden, reward_out));
  if (o.obs_likelihood != Likelihood::None) {
    const int obs_out =
        decoder_outputs(o.obs_likelihood, o.obs_likelihood == Likelihood::Categorical ? o.obs_dim + 1 : o.obs_dim);
    obs_decoder_ = register_module("obs_decoder", make_decoder(o.latent + o.action_width, o.decoder_hidden, obs_out));
  }
}

AgentOutput PredictiveNetImpl::forward(const torch::Tensor& inputs, const torch::Tensor& h0) {
  AgentOutput out;
  auto [seq, h_last] = trunk_.forward(inputs, h0);
  out.recurrent = seq;
  out.h_last = h_last;
  heads(out, inputs);
  return out;
}

AgentOutput PredictiveNetImpl::forward_packed(const torch::Tensor& inputs, const PackedSteps& steps,
                                              const torch::Tensor& states, bool encoder_graph) {
  AgentOutput out;
  if (!encoder_graph && states.defined() && !options_.policy_gradient_to_encoder) {
    // The policy reads a detached belief and nothing else needs the encoder's graph. (A GRU's
    // acting record holds its gates after each state.)
    out.recurrent = states.narrow(-1, 0, options_.hidden_size);
    torch::NoGradGuard no_grad;
    out.bottleneck = bottleneck_->forward(out.recurrent);
  } else {
    out.recurrent = trunk_.packed_states(inputs, steps, states);
    out.bottleneck = linear_rows_node(out.recurrent, bottleneck_->weight, bottleneck_->bias);
  }
  policy_heads(out, inputs);
  return out;
}

torch::Tensor PredictiveNetImpl::encode_packed(const torch::Tensor& inputs, const PackedSteps& steps,
                                               const torch::Tensor& states) {
  return linear_rows_node(trunk_.packed_states(inputs, steps, states), bottleneck_->weight, bottleneck_->bias);
}

void PredictiveNetImpl::heads(AgentOutput& out, const torch::Tensor& inputs) {
  out.bottleneck = bottleneck_->forward(out.recurrent);
  policy_heads(out, inputs);
}

void PredictiveNetImpl::policy_heads(AgentOutput& out, const torch::Tensor& inputs) {
  // The stop-gradient of method §3.3: the encoder learns only from the ELBO.
  const torch::Tensor belief = options_.policy_gradient_to_encoder ? out.bottleneck : out.bottleneck.detach();
  const torch::Tensor x = policy_input(belief, inputs);
  if (x.dim() == 2) {  // packed rows (the update): one node with its own backward
    const PolicyHeadOutput head = policy_head(x, policy_head_weights(hidden_, actor_, critic_));
    out.logits = head.logits;
    out.values = head.values;
    return;
  }
  const torch::Tensor z = torch::tanh(hidden_->forward(x));
  out.logits = actor_->forward(z);
  out.values = critic_->forward(z).squeeze(-1);
}

torch::Tensor PredictiveNetImpl::policy_input(const torch::Tensor& belief, const torch::Tensor& inputs) const {
  if (policy_obs_dim() == 0) return belief;
  return torch::cat({belief, inputs.narrow(-1, 0, policy_obs_dim())}, -1);
}

torch::Tensor PredictiveNetImpl::policy_from_bottleneck(const torch::Tensor& bottleneck, const torch::Tensor& inputs) {
  return actor_->forward(torch::tanh(hidden_->forward(policy_input(bottleneck, inputs))));
}

torch::Tensor PredictiveNetImpl::policy_from_recurrent(const torch::Tensor& recurrent, const torch::Tensor& inputs) {
  return policy_from_bottleneck(bottleneck_->forward(recurrent), inputs);
}

std::vector<torch::Tensor> PredictiveNetImpl::policy_parameters() {
  std::vector<torch::Tensor> p;
  for (auto* m : std::vector<torch::nn::Module*>{hidden_.get(), actor_.get(), critic_.get()})
    for (auto& t : m->parameters()) p.push_back(t);
  if (log_std_.defined()) p.push_back(log_std_);
  return p;
}

std::vector<torch::Tensor> PredictiveNetImpl::encoder_parameters() {
  std::vector<torch::Tensor> p = trunk_.parameters();
  for (auto& t : bottleneck_->parameters()) p.push_back(t);
  return p;
}

std::vector<torch::Tensor> PredictiveNetImpl::vae_parameters() {
  std::vector<torch::Tensor> p = encoder_parameters();
  for (auto& t : reward_decoder_->parameters()) p.push_back(t);
  if (obs_decoder_) {
    for (auto& t : obs_decoder_->parameters()) p.push_back(t);
  }
  return p;
}

torch::Tensor PredictiveNetImpl::decode_reward(const torch::Tensor& m, const torch::Tensor& action) {
  if (options_.reward_per_action) {
    // One head per action: the one-hot of a_t picks its head's outputs.
    const torch::Tensor heads = reward_decoder_->forward(m);
    std::vector<int64_t> shape = heads.sizes().vec();
    shape.back() = options_.num_actions;
    shape.push_back(heads.size(-1) / options_.num_actions);
    return (heads.view(shape) * action.unsqueeze(-1)).sum(-2);
  }
  return reward_decoder_->forward(torch::cat({m, action}, -1));
}

torch::Tensor PredictiveNetImpl::decode_obs(const torch::Tensor& m, const torch::Tensor& action) {
  if (!obs_decoder_) return {};
  return obs_decoder_->forward(torch::cat({m, action}, -1));
}

DecoderWeights PredictiveNetImpl::decoder_weights(const torch::nn::Sequential& decoder) {
  if (!decoder) return {};
  const auto p = decoder->named_parameters();
  return {p["0.weight"], p["0.bias"], p["2.weight"], p["2.bias"]};
}

ActingWeights PredictiveNetImpl::acting_weights() {
  ActingWeights w = trunk_.acting_weights(bottleneck_, false, hidden_, actor_);
  w.policy_obs_dim = policy_obs_dim();
  return w;
}

}  // namespace metarl
