#pragma once
// Bayes-optimal agents: an exact belief filter per task and a solver whose policy maps
// (belief, steps-to-go) to an action.
#include <Eigen/Dense>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>

#include "metarl/env.h"

namespace metarl {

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
};

class BayesSolver {
 public:
  virtual ~BayesSolver() = default;
  virtual std::string name() const = 0;
  virtual void solve() = 0;
  // Discounted value at the initial belief with the task's full horizon to go.
  virtual double initial_value() const = 0;
  virtual std::unique_ptr<BeliefFilter> make_filter() const = 0;
  virtual int act(const Eigen::VectorXd& belief, int steps_to_go) const = 0;
  // Box actions: writes spec.action.dim() values. Only tasks with box actions override it.
  virtual void act_continuous(const Eigen::VectorXd& belief, int steps_to_go, float* action) const;
  // Solver settings for reports (grid sizes, iterations, ...).
  virtual nlohmann::json info() const { return nlohmann::json::object(); }
};

}  // namespace metarl
