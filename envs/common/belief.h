#pragma once
// Bayes-optimal agents: an exact belief filter per task and a solver whose policy maps
// (belief, steps-to-go) to an action.
#include <Eigen/Dense>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "core/resources.h"
#include "envs/common/env.h"

namespace metarl {

// What each entry of a belief vector is, so a state mapped onto beliefs by the analysis
// (method §4.5) can be projected back onto valid beliefs.
struct BeliefSegment {
  enum class Kind {
    Probability,    // independent probabilities: clipped to [0, 1]
    Simplex,        // one distribution: clipped to [0, 1] and renormalized
    UniformSubset,  // one distribution, uniform on its support (deterministic outcomes, as in
                    // the oracle bandit): the nearest such distribution in Euclidean distance
    BanditCounts,   // (pulls, successes) per arm: integers, successes <= pulls, the pulls
                    // summing to the reference belief's total (the steps taken)
    Observed,       // seen directly (the cart's position): taken from the reference belief
  };
  Kind kind;
  int begin;
  int size;
};
using BeliefLayout = std::vector<BeliefSegment>;

// The valid belief nearest (entrywise, per segment) to `mapped`; `reference` is a valid belief
// of the same step, which supplies what is observed rather than inferred.
Eigen::VectorXd project_belief(const BeliefLayout& layout, const Eigen::VectorXd& mapped,
                               const Eigen::VectorXd& reference);

class BeliefFilter {
 public:
  virtual ~BeliefFilter() = default;
  virtual void reset() = 0;
  // The observation o_0 at reset (the cart's start position); most tasks ignore it.
  virtual void observe_initial(const float* /*obs*/) {}
  // Folds in one transition: the action taken, the observation it produced, its reward.
  virtual void update(const Action& action, const float* obs, double reward) = 0;
  virtual Eigen::VectorXd belief() const = 0;
  // E[r | belief, a] for every action: what the greedy posterior-mean baseline maximizes.
  virtual Eigen::VectorXd expected_rewards() const = 0;
  // The meaning of each entry of belief(); one segment list covers the whole vector.
  virtual BeliefLayout layout() const = 0;
};

class BayesSolver {
 public:
  virtual ~BayesSolver() = default;
  virtual std::string name() const = 0;
  virtual void solve() = 0;
  // Discounted value at the initial belief with the task's full horizon to go.
  virtual double initial_value() const = 0;
  // Expected undiscounted episode return of this solver's policy from the initial belief, for
  // solvers that compute it exactly (none by default). An exact reference mean lets an
  // evaluation turn the paired gap to Bayes into a precise estimate of the agent's return.
  virtual std::optional<double> expected_episode_return() const { return std::nullopt; }
  virtual std::unique_ptr<BeliefFilter> make_filter() const = 0;
  virtual int act(const Eigen::VectorXd& belief, int steps_to_go) const = 0;
  // Box actions: writes spec.action.dim() values. Only tasks with box actions override it.
  virtual void act_continuous(const Eigen::VectorXd& belief, int steps_to_go, float* action) const;
  // Solver settings for reports (grid sizes, iterations, ...).
  virtual nlohmann::json info() const { return nlohmann::json::object(); }
  // Memory and time of solve(), from the parameters alone (core/resources.h); the default
  // says "small". Solvers whose size shows only while solving check the limit as they go.
  virtual ResourceEstimate estimate() const { return {}; }
};

// What every caller uses instead of solve(): refuses (Error) when the estimate is past the
// limits, naming `task`, then solves.
void solve_within_limits(BayesSolver& solver, const std::string& task);

}  // namespace metarl
