#pragma once
// An RL algorithm (train.algorithm): one update from one rollout of whole episodes. It
// computes the loss's gradient at the network's outputs and leaves the backward pass and the
// optimizer steps to the agent kind, which may train more beside it (the predictive VAE).
// Each algorithm lives in its own folder and is registered by one line in
// algorithms/algorithm_list.h (algorithm_registry.h).
#include <torch/torch.h>

#include <memory>
#include <string>
#include <vector>

#include "agents/algorithms/algorithm_registry.h"
#include "agents/kinds/agent_kind.h"
#include "agents/trainer/metrics.h"
#include "agents/trainer/rollout.h"
#include "agents/trainer/run_config.h"

namespace metarl {

struct UpdateContext {
  int64_t update = 0;   // 1-based
  double progress = 0;  // 0 at the first update, 1 at the last (for schedules)
  FiniteCheck check;    // stops the run on a non-finite loss or norm
};

class Algorithm {
 public:
  virtual ~Algorithm() = default;
  // metrics.csv columns, after the trainer's own (charts/...).
  virtual void declare_metrics(IntervalMetrics& metrics) const = 0;
  virtual std::string describe() const = 0;  // for train.log (empty: nothing beyond its name)
  virtual void update(const Rollout& rollout, AgentKind& kind, const UpdateContext& context,
                      IntervalMetrics& metrics) = 0;
};

// The update of config.algorithm (algorithm_registry.h).
std::unique_ptr<Algorithm> make_algorithm(const RunConfig& config, const TaskSpec& spec);

// The update's episodes as every algorithm starts from: the rollout's inputs up to the
// longest episode, packed (all N envs).
struct PackedRollout {
  explicit PackedRollout(const Rollout& rollout);
  PackedRollout(const PackedRollout&) = delete;  // `batch` points into it
  PackedRollout& operator=(const PackedRollout&) = delete;
  PackedSteps packed;
  UpdateBatch batch;  // points into `packed` and the rollout
};

// The entropy coefficient at `progress` (loss.entropy_coef -> loss.entropy_coef_final).
double entropy_coef_at(const RunConfig& config, double progress);

}  // namespace metarl
