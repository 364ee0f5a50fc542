#pragma once
// `metarl eval`: a trained run's checkpoint, or the Bayes-optimal / random agent, played on
// fresh evaluation episodes and compared with the references (eval.json's fields).
#include <filesystem>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>

namespace metarl {

struct EvalRequest {
  std::filesystem::path run_dir;     // empty for a reference agent
  std::string checkpoint = "final";  // untrained | final | a path
  std::optional<std::string> task;   // default: the run's task
  std::optional<int64_t> episodes;   // default: the run's eval.episodes (50,000)
  std::string reference_agent;       // "bayes" or "random" when run_dir is empty
  uint64_t seed = 1;                 // reference agents only; a run uses its own seed
  int num_envs = 1000;
  bool force = false;  // replace an earlier result of more episodes in the same file
};

// Returns the eval.json object; for a run it is also written (atomically) to the run dir:
// eval.json for the final checkpoint on the training task at the config's eval.episodes, else
// eval_<checkpoint>[_<task>][_e<N>].json (_e<N> for another episode count than the config's).
// An earlier result of more episodes in that file is never replaced unless request.force.
nlohmann::json run_evaluation(const EvalRequest& request, std::filesystem::path* written = nullptr);

// The file run_evaluation writes into the run directory for this checkpoint and task, and
// `other_episodes` when the episode count is not the config's eval.episodes.
std::string eval_file_name(const std::string& checkpoint, const std::optional<std::string>& task,
                           std::optional<int64_t> other_episodes = std::nullopt);

// `s` with every character but letters, digits, '.' and '-' replaced by '_', for file names.
std::string file_safe(const std::string& s);

// Resolves untrained | final | PATH against a run directory.
std::filesystem::path resolve_checkpoint(const std::filesystem::path& run_dir, const std::string& which);

}  // namespace metarl
