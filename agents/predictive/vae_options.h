#pragma once
// The predictive kinds' own keys (vae.*): declared here for the kinds' registry entries and read
// into VAEOptions by the kinds. No LibTorch here: the config schema reads the declarations.
#include <vector>

#include "core/config.h"

namespace metarl {

struct RunConfig;
struct TaskSpec;

struct VAEOptions {
  double lr = 0, lr_final = 0, adam_eps = 0;  // lr_final resolved (= lr when not annealed)
  double kl_coef = 0;                         // beta_KL; 0 for no_kl (its resolved config says so)
  double gaussian_std = 1, max_grad_norm = 0;
  int buffer_episodes = 0, batch_episodes = 0, steps_per_update = 1;
  double kl_anneal = 0;            // fraction of the updates over which beta_KL rises from 0
  double free_bits = 0;            // lambda of beta_KL max(lambda, KL)
  bool decode_episode = false;     // vae.decode "episode"
  bool reward_per_action = false;  // vae.reward_decoder "per_action"
  // From a resolved run config.
  static VAEOptions from(const RunConfig& config);
};

std::vector<ConfigField> vae_fields();
// The predictive kinds' rules: throws Error naming the key.
void check_vae(const RunConfig& config, const TaskSpec& spec);

}  // namespace metarl
