#pragma once
// The A2C training loop for every agent kind: roll out one full episode in every env
// without autograd, then replay the stored episodes through the fused RNN for the update;
// predictive agents also take a VAE step on the fresh episodes or on a replay batch.
#include <filesystem>

#include "metarl/env.h"
#include "policy/recurrent_agent.h"
#include "trainer/run_config.h"

namespace metarl {

// The network of config.agent_kind for this task, its initial weights drawn from the run
// seed's "init" stream.
RecurrentAgent make_agent(const RunConfig& config, const TaskSpec& spec);

struct TrainSummary {
  int64_t updates = 0, env_steps = 0;
  double wall_seconds = 0;
  double final_return = 0;  // mean episode return of the last logging interval
};

// Trains into `run_dir` (which must not hold a run already): config.json, metrics.csv,
// train.log, checkpoints/{untrained,update_<N>,final}.pt. `show_progress` draws a live
// line on a terminal.
TrainSummary train(const RunConfig& config, const std::filesystem::path& run_dir);

}  // namespace metarl
