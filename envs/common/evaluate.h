#pragma once
// Monte Carlo evaluation of any BatchPolicy, and the two reference policies every result is
// compared with: the Bayes-optimal agent (a solved BayesSolver behind the BatchPolicy
// interface) and the uniform random policy.
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "core/stats.h"
#include "envs/common/belief.h"
#include "envs/common/vec_env.h"

namespace metarl {

struct EvalStats {
  RunningStats episode_return, discounted_return, episode_length;
  // Every episode's return in the order played: two policies evaluated with the same seed,
  // stream and num_envs start episode k from the same env stream, so their returns can be
  // compared episode by episode (a paired difference, far less noisy than two means).
  std::vector<double> returns;
};

// Plays `episodes` fresh episodes in batches of `num_envs`, env i of the batch stepping on
// stream (seed, stream, i). A long one reports its progress; one stage of a longer command
// reports on the command's `overall` progress instead, its episodes counted from `offset`.
EvalStats evaluate(BatchPolicy& policy, const Task& task, int64_t episodes, int num_envs, uint64_t seed,
                   const std::string& stream, bool greedy, Progress* overall = nullptr, double offset = 0);

class RandomPolicy final : public BatchPolicy {
 public:
  explicit RandomPolicy(uint64_t seed) : rng_(seed, "random_policy", 0) {}
  std::string name() const override { return "random"; }
  void begin(const VecEnv& /*vec*/) override {}
  void act(const VecEnv& vec, bool greedy, ActionBatch& actions) override;

 private:
  Rng rng_;
};

// One exact belief filter per env of a VecEnv, kept up to date from the VecEnv's input rows
// (which hold the last action, observation and reward): what every belief-driven policy needs.
class BeliefTracker {
 public:
  // Filters made by `make_filter` (a task's, or the one a solver plans on).
  using FilterFactory = std::function<std::unique_ptr<BeliefFilter>()>;
  explicit BeliefTracker(FilterFactory make_filter) : make_filter_(std::move(make_filter)) {}
  // After vec.reset_all(): fresh filters that have seen o_0.
  void begin(const VecEnv& vec);
  // Folds env i's last transition into its filter (from t = 1 on) and returns the filter.
  const BeliefFilter& advance(const VecEnv& vec, int i);
  // The discrete action env i is about to take (box actions are read back from the input row).
  void record(int i, int action) { last_actions_[i] = action; }
  const BeliefFilter& filter(int i) const { return *filters_[i]; }

 private:
  FilterFactory make_filter_;
  std::vector<std::unique_ptr<BeliefFilter>> filters_;
  std::vector<int> last_actions_;
};

// The greedy posterior-mean baseline (method §1.8): the action with the highest expected
// immediate reward under the exact belief, no look-ahead.
class GreedyPosteriorPolicy final : public BatchPolicy {
 public:
  // On the task's belief filter; `task` must outlive the policy.
  explicit GreedyPosteriorPolicy(const Task& task) : beliefs_([&task] { return task.make_filter(); }) {}
  std::string name() const override { return "greedy_posterior_mean"; }
  void begin(const VecEnv& vec) override { beliefs_.begin(vec); }
  void act(const VecEnv& vec, bool greedy, ActionBatch& actions) override;

 private:
  BeliefTracker beliefs_;
};

// Always the same action (always-listen on Tiger).
class FixedActionPolicy final : public BatchPolicy {
 public:
  FixedActionPolicy(int action, std::string name) : action_(action), name_(std::move(name)) {}
  std::string name() const override { return name_; }
  void begin(const VecEnv& /*vec*/) override {}
  void act(const VecEnv& vec, bool greedy, ActionBatch& actions) override;

 private:
  int action_;
  std::string name_;
};

class BayesPolicy final : public BatchPolicy {
 public:
  // `solver` must already be solved.
  explicit BayesPolicy(std::shared_ptr<const BayesSolver> solver)
      : solver_(solver), beliefs_([solver] { return solver->make_filter(); }) {}
  std::string name() const override { return "bayes:" + solver_->name(); }
  void begin(const VecEnv& vec) override { beliefs_.begin(vec); }
  void act(const VecEnv& vec, bool greedy, ActionBatch& actions) override;
  const BeliefFilter& filter(int i) const { return beliefs_.filter(i); }

 private:
  std::shared_ptr<const BayesSolver> solver_;
  BeliefTracker beliefs_;
};

}  // namespace metarl
