#pragma once
// Checkpoints: model, optimizer, counters and every RNG state, in one torch archive written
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
};

void save_checkpoint(const std::filesystem::path& path, torch::nn::Module& model, torch::optim::Optimizer* optimizer,
                     const TrainingState& state);
// Loads into `model` (and `optimizer` if given); returns the counters and RNG states.
TrainingState load_checkpoint(const std::filesystem::path& path, torch::nn::Module& model,
                              torch::optim::Optimizer* optimizer);

}  // namespace metarl
