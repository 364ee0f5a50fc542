#pragma once
// The recurrent trunk both networks share (RL²'s whole recurrent part, the predictive agent's
// encoder): x_t with its reward one-hot, the per-stream input embeddings, and one recurrent
// layer. A tanh RNN or a GRU runs on the packed path (the Eigen acting step, packed_recurrence
// in the update); an LSTM on the general path (the module's own forward in both).
#include <torch/torch.h>

#include <string>
#include <tuple>
#include <vector>

#include "agents/policy/acting_step.h"
#include "agents/policy/input_embedding.h"
#include "agents/policy/network_init.h"
#include "agents/recurrence/packed_steps.h"

namespace metarl {

enum class Cell { Rnn, Gru, Lstm };
// agent.rnn's words: "rnn", "gru", "lstm".
Cell cell_from_name(const std::string& name);

struct TrunkOptions {
  int input_dim = 0;
  int obs_dim = 0, action_width = 0;  // the input's layout: o_t, then a_{t-1}, then r_{t-1}
  int hidden_size = 64;
  Cell cell = Cell::Rnn;
  int embed_dim = 0;  // per-stream input embedding width; 0 feeds x_t to the layer as is
  RewardOneHot reward_onehot;
  InitScheme init = InitScheme::Torch;
};

class RecurrentTrunk {
 public:
  RecurrentTrunk() = default;
  // Registers "embedding" (embed_dim > 0) and "rnn" on `owner`, in that order: checkpoints
  // name the parameters so, and initialization draws in that order.
  RecurrentTrunk(torch::nn::Module& owner, const TrunkOptions& options);

  // Whether the layer is one the packed path runs (tanh RNN, GRU).
  bool packed() const { return options_.cell != Cell::Lstm; }
  int hidden_size() const { return options_.hidden_size; }
  // The carried state's width: H, or 2 H for an LSTM (h, then the cell c).
  int state_size() const { return packed() ? options_.hidden_size : 2 * options_.hidden_size; }
  torch::Tensor initial_state(int64_t batch) const;  // [1, batch, state_size]

  // inputs [T, N, D] from state [1, N, state_size]: the layer's outputs h_t [T, N, H] and the
  // state after the last step [1, N, state_size].
  std::tuple<torch::Tensor, torch::Tensor> forward(const torch::Tensor& inputs, const torch::Tensor& state);
  // The states h_t [K, H] of packed steps from the zero state, inputs [K, D]. Packed path:
  // packed_recurrence (from `computed`, the acting step's record, when defined). General
  // path: the module's forward over the padded episodes (`computed` unused).
  torch::Tensor packed_states(const torch::Tensor& inputs, const PackedSteps& steps, const torch::Tensor& computed);
  // The acting step's view of the trunk and the layers after it (packed path only).
  ActingWeights acting_weights(const torch::nn::Linear& bottleneck, bool bottleneck_tanh,
                               const torch::nn::Linear& hidden, const torch::nn::Linear& actor);
  // The embedding's parameters, then the layer's.
  std::vector<torch::Tensor> parameters() const;

 private:
  torch::nn::Module& layer() const;
  TrunkOptions options_;
  InputEmbedding embedding_{nullptr};
  torch::nn::RNN rnn_{nullptr};
  torch::nn::GRU gru_{nullptr};
  torch::nn::LSTM lstm_{nullptr};
};

}  // namespace metarl
