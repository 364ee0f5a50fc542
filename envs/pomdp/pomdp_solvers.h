#pragma once
// Solvers for finite POMDPs over alpha vectors: exact finite-horizon value iteration with
// pruning (incremental pruning, Lark's LP filter), and point-based heuristic search value
// iteration (HSVI, Smith & Simmons 2004/2005) that keeps a lower bound (alpha vectors) and an
// upper bound (fast informed bound, then sawtooth over visited beliefs), finite-horizon with
// one pair of bounds per steps-to-go, or infinite-horizon.
#include <Eigen/Dense>
#include <string>
#include <vector>

#include "envs/pomdp/pomdp_file.h"

namespace metarl {

// A finite POMDP as the solvers see it: after each action the agent receives one of Z
// signals, and kernel[a][z](s, s') = P(s', z | s, a). With z = o this is the textbook POMDP;
// with z = (o, reward) it is the POMDP of an agent that also sees its rewards, as a meta-RL
// agent does (the reward can tell states apart).
struct SignalModel {
  int num_states = 0, num_actions = 0, num_signals = 0;
  double discount = 1.0;
  Eigen::MatrixXd reward;                            // S x A: E[r | s, a]
  std::vector<std::vector<Eigen::MatrixXd>> kernel;  // [a][z]
  std::vector<std::vector<int>> signals;             // [a]: the z with a non-zero kernel
  Eigen::VectorXd start;
  // z -> (observation, reward) for the reward-augmented model; empty for the textbook one.
  std::vector<int> signal_observation;
  std::vector<double> signal_reward;

  // P(z | b, a); writes the normalized posterior when it is non-zero.
  double update(const Eigen::VectorXd& belief, int action, int signal, Eigen::VectorXd* posterior) const;
  // The signal of the reward-augmented model for (o, r), -1 if none.
  int find_signal(int observation, double reward) const;
};

// Rewards the reward-augmented model (and the task's reward classes) treat as one value.
bool same_reward(double a, double b);

// Distinct (observation, reward) signals the agent's model may have (each is an S x S
// kernel per action; the search for them is linear in their number).
constexpr size_t kPomdpMaxSignals = 4096;
SignalModel observation_signal_model(const PomdpModel& model);
SignalModel observation_reward_signal_model(const PomdpModel& model);

struct AlphaVector {
  Eigen::VectorXd values;
  int action = 0;
};

// The vectors that are the unique maximum somewhere on the belief simplex (LP margin >
// `tolerance`), after removing pointwise-dominated ones.
std::vector<AlphaVector> prune_alpha_vectors(std::vector<AlphaVector> vectors, double tolerance = 1e-9);
int best_alpha(const std::vector<AlphaVector>& vectors, const Eigen::VectorXd& belief);
// The largest margin by which `alpha` beats every vector of `others` at one belief (Lark's
// LP), and that belief; <= 0 if it is nowhere strictly best.
double alpha_witness(const Eigen::VectorXd& alpha, const std::vector<AlphaVector>& others, Eigen::VectorXd* witness);

struct ExactViLimits {
  int max_vectors = 2000;       // per stage and per pruned intermediate cross-sum
  long max_cross_sum = 250000;  // vectors of one cross-sum before pruning
  double max_seconds = 10.0;
};

// Exact finite-horizon value iteration: stages[k] is the pruned value function with k steps
// to go. `feasible` is false (and `reason` says why) when a limit was hit.
struct ExactViResult {
  bool feasible = false;
  std::string reason;
  std::vector<std::vector<AlphaVector>> stages;
  double seconds = 0.0;
};
ExactViResult exact_value_iteration(const SignalModel& model, int horizon, const ExactViLimits& limits = {});

struct HsviSettings {
  int horizon = 0;             // > 0: finite horizon with that many steps; 0: infinite horizon
  double relative_gap = 5e-4;  // stop when upper - lower <= relative_gap * max(1, |lower|)
  double max_seconds = 60.0;
  int max_depth = 2000;
};

class Hsvi {
 public:
  Hsvi(const SignalModel& model, HsviSettings settings);
  void solve(const Eigen::VectorXd& belief);
  double lower(const Eigen::VectorXd& belief, int steps_to_go) const;
  double upper(const Eigen::VectorXd& belief, int steps_to_go) const;
  // The lower-bound policy's action: its value is at least lower(belief, steps_to_go).
  int act(const Eigen::VectorXd& belief, int steps_to_go) const;
  int trials() const { return trials_; }
  double seconds() const { return seconds_; }
  bool converged() const { return converged_; }
  size_t lower_size(int steps_to_go) const { return lower_[stage(steps_to_go)].size(); }
  size_t upper_size(int steps_to_go) const { return upper_points_[stage(steps_to_go)].size(); }

 private:
  int stage(int steps_to_go) const;
  int next_stage(int stage) const;
  double stage_lower(const Eigen::VectorXd& b, int stage) const;
  double stage_upper(const Eigen::VectorXd& b, int stage) const;
  void backup(const Eigen::VectorXd& b, int stage);
  void explore(const Eigen::VectorXd& b, int stage, int depth, double epsilon);
  double gap_target(double lower_value) const;

  const SignalModel& model_;
  HsviSettings settings_;
  // Per stage (index = steps to go for finite horizons, 0..T; a single stage otherwise).
  std::vector<std::vector<AlphaVector>> lower_;
  std::vector<size_t> lower_kept_;       // set sizes after the last pointwise pruning
  std::vector<Eigen::MatrixXd> fib_;     // S x A fast informed bound Q-values
  std::vector<Eigen::VectorXd> corner_;  // upper bound at the corners of the simplex
  struct Point {
    Eigen::VectorXd belief;
    double value;
  };
  std::vector<std::vector<Point>> upper_points_;
  int trials_ = 0;
  double seconds_ = 0.0;
  bool converged_ = false;
};

}  // namespace metarl
