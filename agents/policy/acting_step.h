#pragma once
// One acting step of a recurrent agent (RNN or GRU -> bottleneck -> tanh MLP -> actor) over
// the network's own parameter tensors: Eigen matrices, products through BLAS. While acting, LibTorch's cost is per op
// (dispatch, allocation, ~25 ops a step), not arithmetic: 16 envs x 64 units is ~0.1 MFLOP.
// The update still goes through the network's forward; a test shows the two agree.
#include <torch/torch.h>

#include <Eigen/Core>
#include <vector>

#include "agents/policy/reward_onehot.h"

namespace metarl {

// One input stream's embedding (InputEmbedding): relu(x[offset, offset + width) W^T + b).
struct EmbeddingWeights {
  int offset = 0, width = 0;
  torch::Tensor w, b;
};

// The parameters one acting step reads, in torch's layouts: Linear weights [out, in]; the
// recurrent layer's weight_ih [G H, in], weight_hh [G H, H] and biases [G H], with G = 1
// (tanh RNN) or 3 (GRU, gates r, z, n). The tensors alias the network's parameters, so they
// follow optimizer steps and loads.
struct ActingWeights {
  RewardOneHot reward_onehot;               // agent.reward_input "onehot": applied to x_t first
  std::vector<EmbeddingWeights> embedding;  // empty: the RNN reads x_t as is
  bool gru = false;
  torch::Tensor w_ih, w_hh, b_ih, b_hh;
  torch::Tensor w_bottleneck, b_bottleneck;
  bool bottleneck_tanh = false;  // RL²: tanh after the bottleneck; predictive: (mu, logvar) as is
  torch::Tensor w_hidden, b_hidden, w_actor, b_actor;
  // The policy MLP also reads o_t = x_t[0, policy_obs_dim) after the bottleneck (predictive
  // agent with agent.policy_obs); w_hidden is then [mlp, B + policy_obs_dim].
  int policy_obs_dim = 0;
};

// The weights of a torch::nn::RNN or GRU (one layer) and the Linear layers after it.
ActingWeights acting_weights_of(torch::nn::Module& recurrent, bool gru, const torch::nn::Linear& bottleneck,
                                bool bottleneck_tanh, const torch::nn::Linear& hidden, const torch::nn::Linear& actor);

// One acting step of a recurrent agent for m envs at once, without autograd.
class AgentStep {
 public:
  using Matrix = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
  virtual ~AgentStep() = default;
  // x [m, input] and h [m, S] (row-major, one env per row; S the carried state's width); h is
  // replaced by the next state and the outputs (logits, or Gaussian means) [m, A] are returned.
  virtual const Matrix& operator()(const Matrix& x, Matrix& h) = 0;
  // A GRU's gates of the last step [m, 4 H]: r, z, n and W_hn h + b_hn (the update's backward
  // through time reads them instead of recomputing them). Empty otherwise.
  virtual const Matrix& gru_gates() const = 0;
};

// The packed path's step: the layers in Eigen, products through BLAS.
class ActingStep final : public AgentStep {
 public:
  explicit ActingStep(ActingWeights weights);
  const Matrix& operator()(const Matrix& x, Matrix& h) override;
  const Matrix& gru_gates() const override { return gates_; }
  int64_t hidden_size() const { return w_.w_hh.size(1); }

 private:
  // A weight's transpose [in, out], the layout BLAS multiplies a few rows by fastest; copied
  // again whenever the weight changed in place (its version counter: optimizer steps, loads).
  struct Transposed {
    torch::Tensor source;
    std::vector<float> data;  // by hand: three LibTorch ops per weight and rollout were a tenth of acting
    int64_t version = -1;
    const float* get();
  };
  void affine(const Matrix& in, Transposed& w, const torch::Tensor& b, Matrix& out);

  ActingWeights w_;
  Transposed w_ih_, w_hh_, w_bottleneck_, w_hidden_, w_actor_;
  std::vector<Transposed> w_embedding_;
  Matrix encoded_, embedded_, input_gates_, hidden_gates_, gates_, bottleneck_, policy_in_, mlp_, out_;  // reused
};

}  // namespace metarl
