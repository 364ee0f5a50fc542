#pragma once
// One recurrent layer (torch's tanh RNN or GRU, gates r, z, n with b_hn inside
// r * (W_hn h + b_hn)) over packed episodes (PackedSteps), as an autograd function with its
// own backward through time. What it saves over the module's forward:
// - the states can come from the acting step, which already ran the layer over the rollout:
//   the update then does no forward of the layer at all;
// - only live rows are computed, never padding;
// - the backward runs one product per step (the carry through W_hh); the weight gradients
//   and the input products are each one product over all steps.
// The parameters stay the module's own tensors (names, shapes, registration order unchanged).
#include <torch/torch.h>

#include "agents/recurrence/packed_steps.h"

namespace metarl {

struct RecurrentWeights {
  bool gru = false;
  torch::Tensor w_ih, w_hh, b_ih, b_hh;  // torch's layouts: [G H, in], [G H, H], [G H], [G H]
};

// The weights of a one-layer torch::nn::RNN or GRU.
RecurrentWeights recurrent_weights(torch::nn::Module& recurrent, bool gru);

// The layer's states [K, H] for the packed steps of inputs x [K, in] from h0 [n_0, H] (the
// envs in the packing's rank order). `computed` [K, H], if defined, are those states already
// computed without autograd (by the acting step, from the same weights): they are returned
// as they are, and the backward runs from them. A GRU's may be [K, 5 H], each state followed
// by the gates the acting step computed for it (r, z, n, W_hn h + b_hn; ActingStep::gru_gates):
// the backward then reads them instead of recomputing them.
torch::Tensor packed_recurrence(const RecurrentWeights& weights, const torch::Tensor& x, const torch::Tensor& h0,
                                const PackedSteps& steps, const torch::Tensor& computed = {});

// packed_recurrence of a one-layer torch::nn::RNN or GRU from the zero state (the agents'
// initial state) over inputs x [K, in] already embedded.
torch::Tensor packed_states_from_zero(torch::nn::Module& recurrent, bool gru, const torch::Tensor& x,
                                      const PackedSteps& steps, const torch::Tensor& computed = {});

}  // namespace metarl
