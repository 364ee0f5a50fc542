#pragma once
// Monte Carlo evaluation of any BatchPolicy, and the two reference policies every result is
// compared with: the Bayes-optimal agent (a solved BayesSolver behind the BatchPolicy
// interface) and the uniform random policy.
#include <memory>
#include <string>
#include <vector>

#include "metarl/belief.h"
#include "metarl/core/stats.h"
#include "metarl/vec_env.h"

namespace metarl {

struct EvalStats {
  RunningStats episode_return, discounted_return, episode_length;
};

// Plays `episodes` fresh episodes in batches of `num_envs`, env i of the batch stepping on
// stream (seed, stream, i).
EvalStats evaluate(BatchPolicy& policy, const Task& task, int64_t episodes, int num_envs, uint64_t seed,
                   const std::string& stream, bool greedy);

class RandomPolicy final : public BatchPolicy {
 public:
  explicit RandomPolicy(uint64_t seed) : rng_(seed, "random_policy", 0) {}
  std::string name() const override { return "random"; }
  void begin(const VecEnv& /*vec*/) override {}
  void act(const VecEnv& vec, bool greedy, int* actions) override;

 private:
  Rng rng_;
};

class BayesPolicy final : public BatchPolicy {
 public:
  // `solver` must already be solved.
  explicit BayesPolicy(std::shared_ptr<const BayesSolver> solver) : solver_(std::move(solver)) {}
  std::string name() const override { return "bayes:" + solver_->name(); }
  void begin(const VecEnv& vec) override;
  void act(const VecEnv& vec, bool greedy, int* actions) override;
  const BeliefFilter& filter(int i) const { return *filters_[i]; }

 private:
  std::shared_ptr<const BayesSolver> solver_;
  std::vector<std::unique_ptr<BeliefFilter>> filters_;
  std::vector<int> last_actions_;
};

}  // namespace metarl
