#include "agents/policy/recurrent_trunk.h"

#include "agents/recurrence/packed_recurrence.h"
#include "core/error.h"

namespace metarl {

Cell cell_from_name(const std::string& name) {
  if (name == "rnn") return Cell::Rnn;
  if (name == "gru") return Cell::Gru;
  if (name == "lstm") return Cell::Lstm;
  throw Error("unknown recurrent cell '" + name + "' (expected rnn, gru or lstm)");
}

RecurrentTrunk::RecurrentTrunk(torch::nn::Module& owner, const TrunkOptions& o) : options_(o) {
  int input = o.reward_onehot.output_dim(o.input_dim);
  if (o.embed_dim > 0) {
    embedding_ =
        owner.register_module("embedding", InputEmbedding(o.obs_dim, o.action_width, o.embed_dim,
                                                          o.reward_onehot.enabled() ? o.reward_onehot.classes() : 1));
    input = embedding_->output_dim();
  }
  switch (o.cell) {
    case Cell::Gru:
      gru_ = owner.register_module("rnn", torch::nn::GRU(torch::nn::GRUOptions(input, o.hidden_size)));
      break;
    case Cell::Rnn:
      rnn_ = owner.register_module(
          "rnn", torch::nn::RNN(torch::nn::RNNOptions(input, o.hidden_size).nonlinearity(torch::kTanh)));
      break;
    case Cell::Lstm:
      lstm_ = owner.register_module("rnn", torch::nn::LSTM(torch::nn::LSTMOptions(input, o.hidden_size)));
      break;
  }
  init_recurrent(layer(), o.init);
}

torch::nn::Module& RecurrentTrunk::layer() const {
  if (gru_) return *gru_.ptr();
  if (rnn_) return *rnn_.ptr();
  return *lstm_.ptr();
}

torch::Tensor RecurrentTrunk::initial_state(int64_t batch) const { return torch::zeros({1, batch, state_size()}); }

std::tuple<torch::Tensor, torch::Tensor> RecurrentTrunk::forward(const torch::Tensor& inputs,
                                                                 const torch::Tensor& state) {
  torch::Tensor x = recurrent_input(options_.reward_onehot, embedding_, inputs);
  if (rnn_) return rnn_->forward(x, state);
  if (gru_) return gru_->forward(x, state);
  // LSTM: the carried state is (h, c) side by side.
  const int64_t H = options_.hidden_size;
  auto [seq, hc] =
      lstm_->forward(x, std::make_tuple(state.narrow(-1, 0, H).contiguous(), state.narrow(-1, H, H).contiguous()));
  return {seq, torch::cat({std::get<0>(hc), std::get<1>(hc)}, -1)};
}

torch::Tensor RecurrentTrunk::packed_states(const torch::Tensor& inputs, const PackedSteps& steps,
                                            const torch::Tensor& computed) {
  if (packed())
    return packed_states_from_zero(layer(), options_.cell == Cell::Gru,
                                   recurrent_input(options_.reward_onehot, embedding_, inputs), steps, computed);
  // The general path: the padded episodes through the module, from the zero state. Each
  // episode's steps are a prefix of its column, so the padding after it changes no live row.
  const torch::Tensor padded = steps.scatter(inputs);
  return steps.gather(std::get<0>(forward(padded, initial_state(steps.num_envs))));
}

ActingWeights RecurrentTrunk::acting_weights(const torch::nn::Linear& bottleneck, bool bottleneck_tanh,
                                             const torch::nn::Linear& hidden, const torch::nn::Linear& actor) {
  if (!packed()) throw Error("the acting step's packed weights exist for a tanh RNN or a GRU only");
  ActingWeights w = acting_weights_of(layer(), options_.cell == Cell::Gru, bottleneck, bottleneck_tanh, hidden, actor);
  if (embedding_) w.embedding = embedding_->acting_weights();
  w.reward_onehot = options_.reward_onehot;
  return w;
}

std::vector<torch::Tensor> RecurrentTrunk::parameters() const {
  std::vector<torch::Tensor> p = embedding_ ? embedding_->parameters() : std::vector<torch::Tensor>{};
  for (auto& t : layer().parameters()) p.push_back(t);
  return p;
}

}  // namespace metarl
