#pragma once
// A trained run's network, loaded from one of its checkpoints: what `eval`, `analyse` and the
// Python module's policies all start from.
#include <filesystem>
#include <string>

#include "agents/policy/recurrent_agent.h"
#include "agents/trainer/checkpoint.h"
#include "agents/trainer/run_config.h"

namespace metarl {

// run_dir/config.json; the error names the directory when it holds no run.
nlohmann::json load_run_config_json(const std::filesystem::path& run_dir);

struct RunNetwork {
  RecurrentAgent net;  // in eval mode
  TrainingState state;
  std::filesystem::path checkpoint;
};

// Builds `config`'s agent and loads run_dir's checkpoint `which` (untrained | final |
// update_N | PATH) into it, refusing a checkpoint of another run or with non-finite weights.
RunNetwork load_run_network(const RunConfig& config, const std::filesystem::path& run_dir, const std::string& which);

}  // namespace metarl
