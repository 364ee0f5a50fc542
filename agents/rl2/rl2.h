#pragma once
// RL² (method §3.2): RNN (tanh, or GRU) -> bottleneck (tanh) -> hidden (tanh) -> actor and
// critic heads, trained end to end by A2C.
#include "agents/policy/input_embedding.h"
#include "agents/policy/network_init.h"
#include "agents/policy/recurrent_agent.h"
#include "agents/policy/recurrent_trunk.h"

namespace metarl {

struct RL2Options {
  int input_dim = 0;
  int obs_dim = 0, action_width = 0;  // the input's layout: o_t, then a_{t-1}, then r_{t-1}
  int num_actions = 0;                // discrete: number of actions; continuous: action dimension
  bool continuous = false;            // Gaussian policy with a state-independent log-std
  double init_log_std = -0.5;
  int hidden_size = 64;
  int bottleneck = 4;
  int mlp_hidden = 32;
  Cell cell = Cell::Rnn;       // tanh RNN, GRU (the packed path) or LSTM (the general path)
  int embed_dim = 0;           // per-stream input embedding width; 0 feeds x_t to the RNN as is
  RewardOneHot reward_onehot;  // agent.reward_input "onehot"; off by default
  InitScheme init = InitScheme::Torch;
};

class RL2NetImpl : public RecurrentAgentImpl {
 public:
  explicit RL2NetImpl(const RL2Options& options);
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
  std::vector<torch::Tensor> policy_parameters() override { return parameters(); }
  const RL2Options& options() const { return options_; }

 private:
  // The layers after the recurrent one.
  void heads(AgentOutput& out, const torch::Tensor& inputs);
  RL2Options options_;
  RecurrentTrunk trunk_;
  torch::nn::Linear bottleneck_{nullptr}, hidden_{nullptr}, actor_{nullptr}, critic_{nullptr};
  torch::Tensor log_std_;
};
TORCH_MODULE(RL2Net);

struct RunConfig;
struct TaskSpec;
// The RL² network of a run config for a task (the "rl2" kind's; rl2_kind.cpp).
RecurrentAgent make_rl2_net(const RunConfig& config, const TaskSpec& spec);

}  // namespace metarl
