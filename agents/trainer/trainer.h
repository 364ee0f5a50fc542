#pragma once
// The A2C training loop for every agent kind: roll out one full episode in every env
// without autograd, keeping the acting step's recurrent states, then update from them over
// the packed live steps (packed_recurrence's own backward through time); predictive agents
// also take a VAE step on the fresh episodes or on a replay batch.
#include <atomic>
#include <filesystem>
#include <string>
#include <vector>

#include "metarl/core/resources.h"
#include "metarl/env.h"
#include "policy/recurrent_agent.h"
#include "trainer/run_config.h"

namespace metarl {

// The network of config.agent_kind for this task, its initial weights drawn from the run
// seed's "init" stream.
RecurrentAgent make_agent(const RunConfig& config, const TaskSpec& spec);

// The bootstrap of A2C's returns (SPEC §3.4): V(x_len) of each episode cut by a time limit
// (truncated[i]), at row len of a [T + 1, N] tensor and zero elsewhere, from the rollout's
// inputs [T + 1, N, D]; undefined when no episode was cut.
torch::Tensor truncation_values(RecurrentAgentImpl& net, const torch::Tensor& inputs, const std::vector<int>& lengths,
                                const std::vector<uint8_t>& truncated);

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
  // Checked after every update: when set (by a SIGTERM/SIGINT handler), write
  // checkpoints/resume.pt and return with `interrupted`.
  const std::atomic<bool>* stop = nullptr;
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

// The checkpoints a resumed run may continue from, newest first: checkpoints/resume.pt,
// update_<N>.pt and untrained.pt by update (resume.pt first on a tie: only it holds the
// replay buffer). The run tries them in turn, so an unreadable newest one is skipped; a
// resume.pt whose update cannot be read is left out and its error added to `skipped`.
// Throws if the run has finished (final.pt exists) or holds no checkpoint.
std::vector<std::filesystem::path> resume_candidates(const std::filesystem::path& run_dir,
                                                     std::vector<std::string>* skipped);

}  // namespace metarl
