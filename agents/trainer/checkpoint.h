#pragma once
// Checkpoints: model, optimizers (A2C, and the VAE's for predictive agents), counters and
// every RNG state, in one torch archive written
// atomically. Loading names the file in every error (missing, corrupt, wrong architecture).
#include <torch/torch.h>

#include <filesystem>
#include <vector>

#include "metarl/core/rng.h"

namespace metarl {

struct TrainingState {
  int64_t update = 0;
  int64_t env_steps = 0;
  std::vector<Rng::State> env_rngs;
  Rng::State policy_rng{};
  Rng::State vae_rng{};  // predictive agents: replay sampling and reparameterization noise
};

// The optimizers a checkpoint holds; either may be null (not saved / not loaded).
struct Optimizers {
  Optimizers(torch::optim::Optimizer* policy_optimizer = nullptr, torch::optim::Optimizer* vae_optimizer = nullptr)
      : policy(policy_optimizer), vae(vae_optimizer) {}
  torch::optim::Optimizer* policy;
  torch::optim::Optimizer* vae;
};

void save_checkpoint(const std::filesystem::path& path, torch::nn::Module& model, Optimizers optimizers,
                     const TrainingState& state);
// Loads into `model` (and the optimizers given); returns the counters and RNG states.
TrainingState load_checkpoint(const std::filesystem::path& path, torch::nn::Module& model, Optimizers optimizers);

}  // namespace metarl
