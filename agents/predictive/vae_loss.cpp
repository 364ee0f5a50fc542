#include "agents/predictive/vae_loss.h"

#include <algorithm>
#include <cmath>

#include "agents/predictive/vae_kernel.h"

namespace metarl {

torch::Tensor gaussian_kl(const torch::Tensor& mu_q, const torch::Tensor& logvar_q, const torch::Tensor& mu_p,
                          const torch::Tensor& logvar_p) {
  return 0.5 * (logvar_p - logvar_q + (logvar_q.exp() + (mu_q - mu_p).pow(2)) * torch::exp(-logvar_p) - 1.0).sum(-1);
}

torch::Tensor sequential_kl(const torch::Tensor& mu, const torch::Tensor& logvar) {
  const int64_t T = mu.size(0);
  const torch::Tensor prior_mu = torch::cat({torch::zeros_like(mu.narrow(0, 0, 1)), mu.narrow(0, 0, T - 1)}, 0);
  const torch::Tensor prior_logvar =
      torch::cat({torch::zeros_like(logvar.narrow(0, 0, 1)), logvar.narrow(0, 0, T - 1)}, 0);
  return gaussian_kl(mu, logvar, prior_mu, prior_logvar);
}

torch::Tensor outcome_nll(Likelihood likelihood, const torch::Tensor& outputs, const torch::Tensor& target,
                          double gaussian_std) {
  switch (likelihood) {
    case Likelihood::Bernoulli: {
      const torch::Tensor logit = outputs.squeeze(-1);
      // -[y log sigma(l) + (1 - y) log(1 - sigma(l))] = softplus(l) - y l, stable for any l.
      return torch::nn::functional::softplus(logit) - target * logit;
    }
    case Likelihood::Categorical:
      return -torch::log_softmax(outputs, -1).gather(-1, target.unsqueeze(-1)).squeeze(-1);
    case Likelihood::Gaussian: {
      const double log_norm = std::log(gaussian_std) + 0.5 * std::log(2.0 * M_PI);
      return (0.5 * ((target - outputs) / gaussian_std).pow(2) + log_norm).sum(-1);
    }
    case Likelihood::None:
      break;
  }
  return torch::zeros(outputs.sizes().slice(0, outputs.dim() - 1));
}

torch::Tensor standard_normal(Rng& rng, at::IntArrayRef shape) {
  torch::Tensor eps = torch::empty(shape);
  float* p = eps.data_ptr<float>();
  for (int64_t k = 0, n = eps.numel(); k < n; ++k) p[k] = static_cast<float>(rng.normal());
  return eps;
}

VAESettings make_vae_settings(const TaskSpec& spec, double kl_coef, double gaussian_std, double free_bits) {
  VAESettings s;
  s.kl_coef = kl_coef;
  s.free_bits = free_bits;
  s.gaussian_std = gaussian_std;
  s.obs_dim = spec.obs_dim;
  s.action_width = spec.action.input_width();
  s.reward_likelihood = spec.reward_likelihood;
  s.obs_likelihood = spec.obs_likelihood;
  std::vector<float> values(spec.reward_values.begin(), spec.reward_values.end());
  s.reward_values = torch::tensor(values);
  return s;
}

DecodePairs decode_pairs(const PackedSteps& steps, bool episode) {
  DecodePairs p;
  if (!episode) {
    for (int64_t k = 0; k < steps.rows(); ++k) p.latent.push_back(k), p.target.push_back(k), p.weight.push_back(1.0F);
    return p;
  }
  const int64_t ranks = steps.steps() > 0 ? steps.batch_sizes[0] : 0;
  for (int64_t r = 0; r < ranks; ++r) {
    int64_t length = 0;  // the episode of rank r is live while n_t > r
    while (length < steps.steps() && steps.batch_sizes[length] > r) ++length;
    for (int64_t t = 0; t < length; ++t)
      for (int64_t j = 0; j < length; ++j) {
        p.latent.push_back(steps.offsets[t] + r);
        p.target.push_back(steps.offsets[j] + r);
        p.weight.push_back(1.0F / static_cast<float>(length));
      }
  }
  return p;
}

VAELoss vae_loss(PredictiveNetImpl& net, const torch::Tensor& bottleneck, const torch::Tensor& next,
                 const PackedSteps& steps, const torch::Tensor& eps, const VAESettings& settings) {
  if (!vae_kernel_covers(settings)) return vae_loss_reference(net, bottleneck, next, steps, eps, settings);
  return vae_loss_kernel(bottleneck, next, steps, eps, settings, net.reward_decoder_weights(),
                         net.obs_decoder_weights(), net.options().reward_per_action);
}

VAELoss vae_loss_reference(PredictiveNetImpl& net, const torch::Tensor& bottleneck, const torch::Tensor& next,
                           const PackedSteps& steps, const torch::Tensor& eps, const VAESettings& s) {
  const torch::Tensor mu = net.mu(bottleneck), logvar = net.logvar(bottleneck);
  torch::Tensor m = mu + torch::exp(0.5 * logvar) * eps;
  // x_{t+1} = (o_{t+1}, a_t, r_t): outcome and action of step t.
  torch::Tensor outcomes = next, weights;
  if (s.decode_episode) {
    // Each latent against every step of its episode: the pairs' latents and x_{j+1}'s.
    DecodePairs pairs = decode_pairs(steps, true);
    const int64_t n = pairs.size();
    m = m.index_select(0, torch::from_blob(pairs.latent.data(), {n}, torch::kInt64).clone());  // kept for backward
    outcomes = next.index_select(0, torch::from_blob(pairs.target.data(), {n}, torch::kInt64).clone());
    weights = torch::from_blob(pairs.weight.data(), {n}).clone();
  }
  const torch::Tensor action = outcomes.narrow(-1, s.obs_dim, s.action_width);
  const torch::Tensor reward = outcomes.select(-1, s.obs_dim + s.action_width);

  torch::Tensor reward_target;
  if (s.reward_likelihood == Likelihood::Bernoulli || s.reward_likelihood == Likelihood::Categorical) {
    const torch::Tensor cls = (reward.unsqueeze(-1) - s.reward_values).abs().argmin(-1);
    reward_target = s.reward_likelihood == Likelihood::Bernoulli ? cls.to(torch::kFloat32) : cls;
  } else {
    reward_target = reward.unsqueeze(-1);
  }
  const torch::Tensor reward_nll =
      outcome_nll(s.reward_likelihood, net.decode_reward(m, action), reward_target, s.gaussian_std);

  torch::Tensor obs_nll;
  if (s.obs_likelihood != Likelihood::None) {
    const torch::Tensor obs = outcomes.narrow(-1, 0, s.obs_dim);
    torch::Tensor obs_target = obs;
    if (s.obs_likelihood == Likelihood::Categorical) {
      // Class obs_dim is the all-zero "no observation" (e.g. Tiger after opening a door).
      obs_target = torch::where(obs.sum(-1) == 0, torch::full_like(obs.argmax(-1), s.obs_dim), obs.argmax(-1));
    }
    obs_nll = outcome_nll(s.obs_likelihood, net.decode_obs(m, action), obs_target, s.gaussian_std);
  }
  // The prior of each step's posterior is the same episode's previous one; N(0, I) at t = 0.
  const int64_t first = steps.steps() > 0 ? steps.batch_sizes[0] : 0;
  const torch::Tensor prev = steps.previous_rows();
  const torch::Tensor prior_mu = torch::cat({torch::zeros_like(mu.narrow(0, 0, first)), mu.index_select(0, prev)});
  const torch::Tensor prior_logvar =
      torch::cat({torch::zeros_like(logvar.narrow(0, 0, first)), logvar.index_select(0, prev)});
  const torch::Tensor kl = gaussian_kl(mu, logvar, prior_mu, prior_logvar);

  const double count = std::max<double>(1.0, static_cast<double>(steps.rows()));
  VAELoss loss;
  // Summed over the decoded outcomes (weighted to one mean per latent) per valid step.
  const auto per_step = [&](const torch::Tensor& nll) {
    return (weights.defined() ? nll * weights : nll).sum() / count;
  };
  loss.reward_nll = per_step(reward_nll);
  loss.obs_nll = obs_nll.defined() ? per_step(obs_nll) : torch::zeros({});
  loss.kl = kl.sum() / count;
  loss.total = loss.reward_nll + loss.obs_nll;
  // At beta_KL 0 (no_kl) the KL is logged but kept out of the loss: untrained, the posterior's
  // variance may shrink until the KL overflows, and 0 * inf would make the loss NaN. While
  // the KL is finite this is the same number and gradient as adding 0 * KL.
  if (s.kl_coef != 0)
    loss.total = loss.total + s.kl_coef * (s.free_bits > 0 ? torch::clamp_min(loss.kl, s.free_bits) : loss.kl);
  return loss;
}

VAELoss vae_loss(PredictiveNetImpl& net, const torch::Tensor& bottleneck, const torch::Tensor& inputs,
                 const torch::Tensor& mask, const torch::Tensor& eps, const VAESettings& settings) {
  const PackedSteps steps = pack_episodes(mask);
  return vae_loss(net, steps.gather(bottleneck), steps.gather(inputs, 1), steps, steps.gather(eps), settings);
}

}  // namespace metarl
