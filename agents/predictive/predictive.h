#pragma once
// Meta-RL with predictive modules (method §3.3, the paper's model): a VAE whose RNN encoder
// gives a diagonal Gaussian posterior q_t = N(mu_t, exp(logvar_t)) over a latent m_t; the
// belief b_t = (mu_t, logvar_t) is the bottleneck, the policy MLP sees only b_t, and the
// decoders predict from (m_t, a_t) the reward r_t and the observation o_{t+1} that a_t
// brings. The policy gradient stops at b_t unless `policy_gradient_to_encoder` (joint_rl).
#include "agents/policy/input_embedding.h"
#include "agents/policy/network_init.h"
#include "agents/policy/recurrent_agent.h"
#include "agents/policy/recurrent_trunk.h"
#include "envs/common/env.h"

namespace metarl {

struct PredictiveOptions {
  int input_dim = 0;
  int num_actions = 0;      // discrete: number of actions; continuous: action dimension
  int action_width = 0;     // width of the action encoding in the input (one-hot or raw)
  bool continuous = false;  // Gaussian policy with a state-independent log-std
  double init_log_std = -0.5;
  int hidden_size = 64;
  int latent = 2;  // L; the bottleneck is 2L wide
  int mlp_hidden = 32;
  int decoder_hidden = 32;
  Cell cell = Cell::Rnn;  // tanh RNN, GRU (the packed path) or LSTM (the general path)
  bool policy_gradient_to_encoder = false;
  Likelihood reward_likelihood = Likelihood::Gaussian;
  int reward_classes = 0;  // categorical rewards
  // vae.reward_decoder "per_action": the reward decoder reads m_t alone and has one output
  // head per action (VariBAD's multi-head decoder), instead of reading (m_t, a_t). Discrete actions.
  bool reward_per_action = false;
  Likelihood obs_likelihood = Likelihood::None;
  int obs_dim = 0;
  int embed_dim = 0;           // per-stream input embedding width of the encoder; 0 feeds x_t as is
  RewardOneHot reward_onehot;  // agent.reward_input "onehot"; off by default
  InitScheme init = InitScheme::Torch;
  // The policy MLP reads o_t beside b_t (the authors' policy_mlp_use_observations). The
  // paper's policy reads b_t alone, and its claim that b_t suffices rests on that.
  bool policy_obs = false;
};

// A decoder's two Linear layers (torch layouts: w1 [hidden, in], w2 [out, hidden]).
struct DecoderWeights {
  torch::Tensor w1, b1, w2, b2;
  bool defined() const { return w1.defined(); }
};

// Outputs per decoder: Bernoulli 1 logit, categorical one logit per class, Gaussian the means.
int decoder_outputs(Likelihood likelihood, int classes_or_dim);

class PredictiveNetImpl : public RecurrentAgentImpl {
 public:
  explicit PredictiveNetImpl(const PredictiveOptions& options);
  // bottleneck = (mu, logvar) with the encoder's graph attached (the VAE loss reuses it);
  // logits and values come from the policy on b_t, detached unless joint_rl.
  AgentOutput forward(const torch::Tensor& inputs, const torch::Tensor& h0) override;
  AgentOutput forward_packed(const torch::Tensor& inputs, const PackedSteps& steps, const torch::Tensor& states,
                             bool encoder_graph = true) override;
  torch::Tensor policy_from_bottleneck(const torch::Tensor& bottleneck, const torch::Tensor& inputs) override;
  torch::Tensor policy_from_recurrent(const torch::Tensor& recurrent, const torch::Tensor& inputs) override;
  ActingWeights acting_weights() override;
  bool packed() const override { return trunk_.packed(); }
  torch::Tensor initial_state(int64_t batch) const override { return trunk_.initial_state(batch); }
  bool continuous() const override { return options_.continuous; }
  int num_actions() const override { return options_.num_actions; }
  torch::Tensor log_std() const override { return log_std_; }
  std::vector<torch::Tensor> policy_parameters() override;
  // The belief b_t = (mu, logvar) [K, 2L] over packed steps, with the encoder's graph: what
  // the VAE loss needs, without the policy's layers.
  torch::Tensor encode_packed(const torch::Tensor& inputs, const PackedSteps& steps, const torch::Tensor& states = {});
  std::vector<torch::Tensor> vae_parameters();  // encoder and decoders
  std::vector<torch::Tensor> encoder_parameters();
  const PredictiveOptions& options() const { return options_; }

  // Decoder outputs for latents m [.., L] and action encodings [.., action_width].
  torch::Tensor decode_reward(const torch::Tensor& m, const torch::Tensor& action);
  torch::Tensor decode_obs(const torch::Tensor& m, const torch::Tensor& action);  // undefined: no obs
  DecoderWeights reward_decoder_weights() const { return decoder_weights(reward_decoder_); }
  DecoderWeights obs_decoder_weights() const { return decoder_weights(obs_decoder_); }  // undefined: no obs
  torch::Tensor mu(const torch::Tensor& bottleneck) const { return bottleneck.narrow(-1, 0, options_.latent); }
  torch::Tensor logvar(const torch::Tensor& bottleneck) const {
    return bottleneck.narrow(-1, options_.latent, options_.latent);
  }

 private:
  void heads(AgentOutput& out, const torch::Tensor& inputs);         // bottleneck and policy from out.recurrent
  void policy_heads(AgentOutput& out, const torch::Tensor& inputs);  // policy from out.bottleneck
  // What the policy MLP reads: b_t, and o_t from the step's inputs under policy_obs.
  torch::Tensor policy_input(const torch::Tensor& belief, const torch::Tensor& inputs) const;
  int policy_obs_dim() const { return options_.policy_obs ? options_.obs_dim : 0; }
  static DecoderWeights decoder_weights(const torch::nn::Sequential& decoder);

  PredictiveOptions options_;
  RecurrentTrunk trunk_;
  torch::nn::Linear bottleneck_{nullptr}, hidden_{nullptr}, actor_{nullptr}, critic_{nullptr};
  torch::Tensor log_std_;
  torch::nn::Sequential reward_decoder_{nullptr}, obs_decoder_{nullptr};
};
TORCH_MODULE(PredictiveNet);

}  // namespace metarl
