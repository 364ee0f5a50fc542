#pragma once
// The VAE objective of method §3.3, per valid step t of an episode:
//   -ELBO_t = -log p(r_t | m_t, a_t) - log p(o_{t+1} | m_t, a_t) + beta_KL KL(q_t || q_{t-1}),
// with m_t ~ q_t reparameterized, q_{-1} = N(0, I) and the prior q_{t-1} not detached.
// Everything the loss needs is in the stored network inputs: x_{t+1} = (o_{t+1}, a_t, r_t),
// so the latent that chose a_t (from x_0..x_t) is the one that predicts its outcome.
#include <torch/torch.h>

#include <vector>

#include "agents/predictive/predictive.h"
#include "agents/recurrence/packed_steps.h"
#include "core/rng.h"
#include "envs/common/env.h"

namespace metarl {

// KL(N(mu_q, exp(logvar_q)) || N(mu_p, exp(logvar_p))) summed over the last dimension.
torch::Tensor gaussian_kl(const torch::Tensor& mu_q, const torch::Tensor& logvar_q, const torch::Tensor& mu_p,
                          const torch::Tensor& logvar_p);
// [T, B]: KL(q_t || q_{t-1}) for mu, logvar [T, B, L], with q_{-1} = N(0, I).
torch::Tensor sequential_kl(const torch::Tensor& mu, const torch::Tensor& logvar);

// Negative log-likelihood per element ([..]) of an outcome under a decoder's outputs [.., K]:
// Bernoulli (target 0/1 floats), categorical (int64 class indices), Gaussian with standard
// deviation `gaussian_std` (targets [.., K], summed over K).
torch::Tensor outcome_nll(Likelihood likelihood, const torch::Tensor& outputs, const torch::Tensor& target,
                          double gaussian_std);

struct VAESettings {
  double kl_coef = 0.01;   // beta_KL of this step (vae.kl_anneal changes it during training)
  double free_bits = 0.0;  // the loss's KL term is beta_KL max(free_bits, KL)
  double gaussian_std = 1.0;
  // vae.decode "episode": each latent m_t decodes the outcome of every step of its episode,
  // past and future (VariBAD's decode_past / decode_future), not only its own step's.
  bool decode_episode = false;
  int obs_dim = 0;
  int action_width = 0;
  Likelihood reward_likelihood = Likelihood::Gaussian;
  Likelihood obs_likelihood = Likelihood::None;
  torch::Tensor reward_values;  // [K] for Bernoulli / categorical rewards
};
VAESettings make_vae_settings(const TaskSpec& spec, double kl_coef, double gaussian_std, double free_bits = 0);

struct VAELoss {
  torch::Tensor total;  // -ELBO per valid step: what the VAE optimizer minimizes
  // Per valid step; under decode_episode each step's is the mean over the steps its latent decodes.
  torch::Tensor reward_nll;
  torch::Tensor obs_nll;  // per valid step (0 without observations)
  torch::Tensor kl;       // KL(q_t || q_{t-1}) per valid step, before beta_KL
};

// The decoded outcomes: for each, the packed row of the latent that decodes it, the packed
// row of the step whose outcome it is, and its weight in the loss. A step's own outcome
// (weight 1), or under `episode` (vae.decode "episode") every step of the latent's episode,
// weighted 1 / (episode length) so that each latent's decoded steps make one mean.
struct DecodePairs {
  std::vector<int64_t> latent, target;
  std::vector<float> weight;
  int64_t size() const { return static_cast<int64_t>(latent.size()); }
};
DecodePairs decode_pairs(const PackedSteps& steps, bool episode);

// Standard normal draws from the run's own stream (so a checkpoint holds all the VAE's randomness).
torch::Tensor standard_normal(Rng& rng, at::IntArrayRef shape);

// Over packed episodes (PackedSteps, the trainer's layout): bottleneck [K, 2L] = (mu, logvar)
// of each live step, next [K, D] its x_{t+1}, eps [K, L] standard normal draws.
// It runs as one node with its own backward (vae_kernel.h) where that covers the settings.
VAELoss vae_loss(PredictiveNetImpl& net, const torch::Tensor& bottleneck, const torch::Tensor& next,
                 const PackedSteps& steps, const torch::Tensor& eps, const VAESettings& settings);
// The same loss as a chain of LibTorch ops under autograd: the general path, and the
// reference the kernel is tested against.
VAELoss vae_loss_reference(PredictiveNetImpl& net, const torch::Tensor& bottleneck, const torch::Tensor& next,
                           const PackedSteps& steps, const torch::Tensor& eps, const VAESettings& settings);

// Padded: bottleneck [T, B, 2L] from the encoder over inputs[0..T-1]; inputs [T + 1, B, D];
// mask [T, B] marks valid steps (a prefix of each episode); eps [T, B, L].
VAELoss vae_loss(PredictiveNetImpl& net, const torch::Tensor& bottleneck, const torch::Tensor& inputs,
                 const torch::Tensor& mask, const torch::Tensor& eps, const VAESettings& settings);

}  // namespace metarl
