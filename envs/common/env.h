#pragma once
// The common env interface (pure C++/Eigen; no LibTorch). OpenSpiel-style split: a `Task`
// is the immutable description of a task family (spec, parameters, solvers); an `Env` is
// one mutable instance that samples a new hidden task parameter at every reset.
#include <Eigen/Dense>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "core/rng.h"

namespace metarl {

// method.md conventions: one discount for every task, agent and solver of the paper (tasks loaded
// from files may declare their own in TaskSpec::discount).
constexpr double kPaperDiscount = 0.95;

struct ActionSpace {
  bool discrete = true;
  int n = 0;                // number of actions (discrete)
  std::vector<double> low;  // bounds per dimension (box)
  std::vector<double> high;
  int dim() const { return discrete ? 1 : static_cast<int>(low.size()); }
  // Width of the action part of the network input: one-hot (discrete) or raw values (box).
  int input_width() const { return discrete ? n : static_cast<int>(low.size()); }
};

// How the predictive agent's decoders model an outcome (method §3.3): a binary value
// (Bernoulli), one of a finite set of values (categorical) or a real value (Gaussian).
enum class Likelihood { None, Bernoulli, Categorical, Gaussian };
const char* likelihood_name(Likelihood likelihood);

// Plain data describing a task: shapes, bounds, horizon.
struct TaskSpec {
  std::string name;  // family name, e.g. "tiger"
  std::string id;    // canonical task string with every parameter, e.g. "tiger(accuracy=0.8,...)"
  int obs_dim = 0;
  double obs_low = 0.0, obs_high = 1.0;
  ActionSpace action;
  int horizon = 1;
  double reward_min = 0.0, reward_max = 0.0;
  double discount = kPaperDiscount;
  std::vector<std::string> action_names;
  // Rewards: Bernoulli over reward_values = {class 0, class 1}, categorical over
  // reward_values (sorted), or Gaussian. Observations: categorical means o_t is one-hot
  // or all zero (obs_dim + 1 classes, the last one "no observation"); None when obs_dim = 0.
  Likelihood reward_likelihood = Likelihood::Gaussian;
  std::vector<double> reward_values;
  Likelihood obs_likelihood = Likelihood::None;
  // Class of a reward under a Bernoulli/categorical likelihood (within 1e-6), -1 if none.
  int reward_class(double reward) const;
  // Class of an observation under the categorical likelihood, -1 if it is not one-hot or zero.
  int obs_class(const float* obs) const;
  int obs_classes() const { return obs_dim + 1; }
  // Network input x_t = concat(o_t, action encoding of a_{t-1}, r_{t-1}) (method §3.1).
  int input_dim() const { return obs_dim + action.input_width() + 1; }
};

struct Action {
  int index = 0;                  // discrete action
  const float* values = nullptr;  // box action, spec.action.dim() values
};

struct TaskSpec;
// The one check of every step (VecEnv, the Python module's Env): throws Error naming the task
// (and env i if >= 0) unless `action` is in the task's space — an index in [0, n), or dim()
// finite numbers (a NaN or infinite velocity would make every later observation NaN).
void check_action(const TaskSpec& spec, const Action& action, int env = -1);

struct StepResult {
  double reward = 0.0;
  // The episode ended: by the task (a door was opened) or by reaching the horizon T, which is
  // part of every task (method §3.4; Gymnasium's meaning). Its return gets no bootstrap.
  bool terminated = false;
  // Cut by a time limit that is not part of the task (a bootstrap may then stand in for the
  // rest). No task of method §1 does this.
  bool truncated = false;
};

class Env {
 public:
  virtual ~Env() = default;
  virtual const TaskSpec& spec() const = 0;
  // Samples a new task instance; writes o_0 (obs_dim floats) into `obs`.
  virtual void reset(Rng& rng, float* obs) = 0;
  // Advances one step; writes the next observation into `obs`.
  virtual StepResult step(const Action& action, Rng& rng, float* obs) = 0;
  virtual int t() const = 0;  // steps taken in this episode
  virtual std::unique_ptr<Env> clone() const = 0;
  // For analysis only (the agent never sees these): the hidden task state, and
  // E[r | hidden state, a] for every discrete action.
  virtual Eigen::VectorXd hidden_state() const = 0;
  virtual Eigen::VectorXd expected_rewards() const = 0;
  // E[r | hidden state, a] for any action; box tasks override it.
  virtual double expected_reward(const Action& action) const { return expected_rewards()(action.index); }
};

class BayesSolver;
class BatchPolicy;
class BeliefFilter;

class Task {
 public:
  virtual ~Task() = default;
  virtual const TaskSpec& spec() const = 0;
  virtual std::unique_ptr<Env> make_env() const = 0;
  // Bayes-optimal solvers, the reference (finite-horizon, method §2) first. Unsolved.
  virtual std::vector<std::unique_ptr<BayesSolver>> make_solvers() const = 0;
  // The task's parameters as JSON ({"name": ..., "param": value, ...}).
  virtual nlohmann::json to_json() const = 0;
  // The exact Bayes filter of the task's hidden state given what the agent sees (method §2),
  // fresh; the solvers plan on the same belief.
  virtual std::unique_ptr<BeliefFilter> make_filter() const = 0;
  // The simple baseline method §1.8 puts in tables: by default the greedy posterior-mean policy
  // (on make_filter()'s belief) for discrete actions and none (nullptr) for box actions; a
  // task with a better-known baseline (Tiger: always listen) overrides it. The policy may
  // refer to the task, which must outlive it. Defined in envs/common/evaluate.cpp.
  virtual std::unique_ptr<BatchPolicy> make_baseline_policy() const;
};

}  // namespace metarl
