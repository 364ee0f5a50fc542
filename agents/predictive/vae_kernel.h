#pragma once
// The VAE loss of vae_loss.h as one autograd node with a hand-written backward: the
// reparameterized latents, both decoders (Linear, ReLU, Linear), the outcomes' negative
// log-likelihoods and the KL to the previous posterior, on raw buffers with BLAS products.
// As a chain of LibTorch ops the same loss was ~60 ops forward and as many backward, each
// with its dispatch and allocation: at 64 units those fixed costs, not arithmetic, were a
// fifth of a predictive update. The gradient for a unit upstream gradient is computed in
// the forward (the loss is always backpropagated), the backward only scales it.
#include <torch/torch.h>

#include "agents/predictive/vae_loss.h"

namespace metarl {

// Whether the kernel computes the loss under these settings (the rest: vae_loss_reference).
// It covers every likelihood the tasks use: rewards Bernoulli, categorical or Gaussian;
// observations none, categorical or Gaussian.
bool vae_kernel_covers(const VAESettings& settings);

// vae_loss's packed form, same arguments; `obs` undefined without an observation decoder.
// `reward_per_action`: the reward decoder reads m_t alone and its outputs are one head per
// action (num_actions heads), picked by the action's encoding.
VAELoss vae_loss_kernel(const torch::Tensor& bottleneck, const torch::Tensor& next, const PackedSteps& steps,
                        const torch::Tensor& eps, const VAESettings& settings, const DecoderWeights& reward,
                        const DecoderWeights& obs, bool reward_per_action);

}  // namespace metarl
