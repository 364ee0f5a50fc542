#pragma once
// Checkpoints: model, optimizers (A2C, and the VAE's for predictive agents), counters and
// every RNG state and the run's resolved config, in one torch archive sealed with our own
// checksum (core/sealed_archive.h) and written atomically. Loading checks the seal before
// LibTorch parses the file, and names the file in every error (missing, corrupt, wrong
// architecture).
#include <torch/torch.h>

#include <filesystem>
#include <nlohmann/json.hpp>
#include <optional>
#include <vector>

#include "agents/predictive/episode_buffer.h"
#include "core/rng.h"
#include "core/stats.h"

namespace metarl {

struct TrainingState {
  int64_t update = 0;
  int64_t env_steps = 0;
  std::vector<Rng::State> env_rngs;
  Rng::State policy_rng{};
  Rng::State vae_rng{};  // predictive agents: replay sampling and reparameterization noise
  // What a resumed run needs to continue bit for bit between logging rows (absent from
  // checkpoints written before resume existed: they load with these empty).
  std::vector<RunningStats> interval_stats;  // the open logging interval's accumulators
  double wall_seconds = 0;                   // training time up to this checkpoint
  double last_row_wall_seconds = 0;          // ... up to the last metrics row
  int64_t last_row_env_steps = 0;
  double last_logged_return = 0;
  std::optional<EpisodeBuffer::State> buffer;  // the VAE's replay buffer
  std::optional<RunningStats> return_stats;    // loss.normalize_rewards' statistics
  // The resolved config (JSON) of the run that wrote the checkpoint; empty in checkpoints
  // written before format 2.
  std::string run_config;
  // config_digest(canonical_config(run config)): resume compares it with the run's config.json;
  // empty in checkpoints written before it existed (they resume as before, unchecked).
  std::string config_digest;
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
// For eval and analyse: throws unless the checkpoint was written by a run of `resolved`'s task
// and agent (checkpoints before format 2 record no config and pass), and unless every weight
// of `model` (loaded from it) is finite.
void require_checkpoint_of(const std::filesystem::path& path, const TrainingState& state,
                           const nlohmann::json& resolved, torch::nn::Module& model);
// The update count a checkpoint was written at (reads the file; names it in errors).
int64_t checkpoint_update(const std::filesystem::path& path);
// The run config and config digest a checkpoint records (TrainingState's), read without a
// model; both empty in checkpoints written before them.
std::pair<std::string, std::string> checkpoint_config(const std::filesystem::path& path);

}  // namespace metarl
