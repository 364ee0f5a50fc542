#pragma once
// What every memory-based agent (RL², predictive and its ablations) offers the trainer, the
// acting policy, evaluation and the analysis: one forward over a [T, N, input] sequence that
// serves both acting (T = 1, carrying the hidden state) and the update (whole episodes
// through the fused RNN), and the layers the analysis reads.
#include <torch/torch.h>

#include <vector>

#include "agents/policy/acting_step.h"
#include "agents/recurrence/packed_steps.h"

namespace metarl {

struct AgentOutput {
  torch::Tensor logits;      // [T, N, A]: action logits, or the Gaussian means (continuous)
  torch::Tensor values;      // [T, N]
  torch::Tensor bottleneck;  // [T, N, B]: RL²: after tanh; predictive: (mu, logvar)
  torch::Tensor recurrent;   // [T, N, H]
  torch::Tensor h_last;      // [1, N, S]: the carried state (S = H; an LSTM's h and c: 2 H)
};

class RecurrentAgentImpl : public torch::nn::Module {
 public:
  virtual AgentOutput forward(const torch::Tensor& inputs, const torch::Tensor& h0) = 0;
  // The update's pass over whole episodes, packed (PackedSteps: live rows only): inputs
  // [K, D] are each live step's x_t, `states` [K, H] the recurrent states the acting step (a GRU's [K, 5 H], with its
  // gates; see packed_recurrence) computed for them from the same weights (undefined: computed here). The outputs have
  // K rows (logits [K, A], values [K], ...); h_last is undefined. The recurrent layer runs as packed_recurrence, with
  // its own backward through time. `encoder_graph` false says no gradient will flow into the recurrent layer from these
  // outputs (the predictive agent's policy pass while its VAE trains on replayed episodes): an agent may then skip
  // building it.
  virtual AgentOutput forward_packed(const torch::Tensor& inputs, const PackedSteps& steps, const torch::Tensor& states,
                                     bool encoder_graph = true) = 0;
  virtual torch::Tensor initial_state(int64_t batch) const = 0;
  virtual bool continuous() const = 0;
  virtual int num_actions() const = 0;        // discrete: actions; continuous: action dimension
  virtual torch::Tensor log_std() const = 0;  // [A] for a Gaussian policy, undefined otherwise
  // What the A2C optimizer trains (RL²: everything; predictive: the policy MLP).
  virtual std::vector<torch::Tensor> policy_parameters() = 0;
  // What the policy outputs (logits, or Gaussian means) from a given state of one of the
  // layers the analysis reads, [..., B] or [..., H]: the agent's readout of a state mapped
  // onto that layer (method §4.5). `inputs` [..., D] are the steps' network inputs x_t; only a
  // policy that reads o_t beside its state (predictive with agent.policy_obs) uses them.
  virtual torch::Tensor policy_from_bottleneck(const torch::Tensor& bottleneck, const torch::Tensor& inputs) = 0;
  virtual torch::Tensor policy_from_recurrent(const torch::Tensor& recurrent, const torch::Tensor& inputs) = 0;
  // Whether acting and the update take the packed path: the Eigen acting step over
  // acting_weights() and packed_recurrence over the acting step's states. Otherwise the
  // general path: forward (T = 1, NetworkStep) while acting, and forward_packed from the
  // network's own forward over the padded episodes.
  virtual bool packed() const = 0;
  // The layers one acting step runs through (AgentPolicy computes it in Eigen); the same
  // function of (input, state) as forward's logits for T = 1. Packed networks only.
  virtual ActingWeights acting_weights() = 0;
};

using RecurrentAgent = std::shared_ptr<RecurrentAgentImpl>;

}  // namespace metarl
