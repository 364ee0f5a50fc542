#pragma once
// The training loop for every agent kind and algorithm: roll out one full episode in every
// env without autograd, keeping the acting step's recurrent states (trainer/rollout.h), then
// hand the rollout to the algorithm (algorithms/algorithm.h: A2C, PPO), which computes the
// loss's gradient and has the agent kind (kinds/agent_kind.h) take the optimizer steps and
// its own training (the predictive VAE). Metrics are named where they are computed.
#include <atomic>
#include <filesystem>
#include <string>
#include <vector>

#include "agents/algorithms/bootstrap.h"
#include "agents/kinds/kind_registry.h"
#include "agents/policy/recurrent_agent.h"
#include "agents/trainer/run_config.h"
#include "core/resources.h"
#include "envs/common/env.h"

namespace metarl {

struct TrainSummary {
  int64_t updates = 0, env_steps = 0;
  double wall_seconds = 0;
  double final_return = 0;    // mean episode return of the last logging interval
  bool interrupted = false;   // stopped early; checkpoints/resume.pt holds where it stopped
  int64_t resumed_from = -1;  // the update a resumed run continued from (-1: a fresh run)
};

struct TrainOptions {
  // Continue the run already in run_dir (its config.json must equal `config`) from its
  // newest checkpoint; metrics.csv is cut back to that update. A resumed run ends with the
  // same metrics, bit for bit, as one never interrupted (the timing columns aside).
  bool resume = false;
  // With resume: `config` may raise the run's train.updates (and nothing else), extending a
  // finished or stopped run (extension_refusal says when its schedules do not allow it). The
  // old final.pt becomes update_<N>.pt and config.json records the new length; the run then
  // continues as one trained for the new length from the start would (constant schedules).
  bool extend = false;
  // Checked after every update: when set (by a SIGTERM/SIGINT handler), write
  // checkpoints/resume.pt and return with `interrupted`.
  const std::atomic<bool>* stop = nullptr;
  // The build that trains, e.g. "metarl 0.1.0 (commit 1a2b3c4)": appended, with the update it
  // starts from, to RUN/provenance.json at every start and resume, so a run says which
  // binaries made it (a long run may be resumed by another). Empty: recorded as "unknown".
  std::string build;
  // With resume: continue although config.json was edited since the checkpoint was written
  // (the keys are logged). Without it such a resume is refused, naming the keys.
  bool allow_config_change = false;
  int64_t stop_after_update = 0;  // > 0: behave as if stopped after this update (tests)
  int64_t kill_after_update = 0;  // > 0: return after this update writing nothing, as a SIGKILL (tests)
};

// Trains into `run_dir` (which must not hold a run already, unless resuming): config.json,
// metrics.csv, train.log, checkpoints/{untrained,update_<N>,final}.pt. The VAE's replay
// buffer (up to hundreds of MB) is only in checkpoints/resume.pt, which a replay run rewrites
// at every periodic checkpoint (so a killed run resumes) and removes when it finishes. On a terminal a
// live progress line replaces the per-interval log lines on stderr.
TrainSummary train(const RunConfig& config, const std::filesystem::path& run_dir, const TrainOptions& options = {});

// The peak memory of training `config` on `spec`, from the sizes alone (checked before the
// run allocates anything).
ResourceEstimate training_memory(const RunConfig& config, const TaskSpec& spec);

// Why `run`'s config (`saved`, resolved) cannot be extended to `config`'s train.updates, or ""
// if it can: more updates than it has, schedules that do not depend on the run's length (the
// learning rates and the entropy coefficient constant), and, for a finished run, no VAE
// replay buffer (it is dropped when a run finishes).
std::string extension_refusal(const nlohmann::json& saved, const RunConfig& config, bool finished);

// The checkpoints a resumed run may continue from, newest first: checkpoints/resume.pt,
// update_<N>.pt and untrained.pt by update (resume.pt first on a tie: only it holds the
// replay buffer). The run tries them in turn, so an unreadable newest one is skipped; a
// resume.pt whose update cannot be read is left out and its error added to `skipped`.
// Throws if the run has finished (final.pt exists) or holds no checkpoint.
std::vector<std::filesystem::path> resume_candidates(const std::filesystem::path& run_dir,
                                                     std::vector<std::string>* skipped);

}  // namespace metarl
