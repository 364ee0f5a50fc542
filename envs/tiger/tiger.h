#pragma once
// Tiger, stationary and dynamic (method §1.3, §1.4). Actions: 0 open-left, 1 open-right,
// 2 listen. Observation: one-hot (heard-left, heard-right), zeros at reset and after opening.
// Opening a door ends the episode. With stay_prob < 1 the tiger moves after every listen.
#include <vector>

#include "envs/common/belief.h"
#include "envs/common/env.h"

namespace metarl {

struct TigerParams {
  double accuracy = 0.85;
  int horizon = 20;
  double stay_prob = 1.0;
  static constexpr double kTigerReward = -100.0;
  static constexpr double kTreasureReward = 10.0;
  static constexpr double kListenReward = -1.0;
  static constexpr int kOpenLeft = 0, kOpenRight = 1, kListen = 2;
};

class TigerTask final : public Task {
 public:
  explicit TigerTask(TigerParams params);
  const TaskSpec& spec() const override { return spec_; }
  std::unique_ptr<Env> make_env() const override;
  std::vector<std::unique_ptr<BayesSolver>> make_solvers() const override;
  nlohmann::json to_json() const override;
  // Always listen (method §1.8): the baseline a Tiger table shows.
  std::unique_ptr<BatchPolicy> make_baseline_policy() const override;
  std::unique_ptr<BeliefFilter> make_filter() const override;
  const TigerParams& params() const { return params_; }

 private:
  TigerParams params_;
  TaskSpec spec_;
};

class TigerEnv final : public Env {
 public:
  TigerEnv(const TaskSpec& spec, TigerParams params) : spec_(spec), params_(params) {}
  const TaskSpec& spec() const override { return spec_; }
  void reset(Rng& rng, float* obs) override;
  StepResult step(const Action& action, Rng& rng, float* obs) override;
  int t() const override { return t_; }
  std::unique_ptr<Env> clone() const override { return std::make_unique<TigerEnv>(*this); }
  // (1) if the tiger is behind the left door, else (0).
  Eigen::VectorXd hidden_state() const override;
  Eigen::VectorXd expected_rewards() const override;
  void set_tiger_left(bool left) { tiger_left_ = left; }

 private:
  TaskSpec spec_;  // a copy: an env may outlive the task that made it
  TigerParams params_;
  bool tiger_left_ = true;
  int t_ = 0;
};

// Belief convention: a single number, P(tiger behind the left door | history).
class TigerFilter final : public BeliefFilter {
 public:
  explicit TigerFilter(TigerParams params) : params_(params) {}
  void reset() override { p_left_ = 0.5; }
  void update(const Action& action, const float* obs, double reward) override;
  Eigen::VectorXd belief() const override { return Eigen::VectorXd::Constant(1, p_left_); }
  Eigen::VectorXd expected_rewards() const override;
  BeliefLayout layout() const override { return {{BeliefSegment::Kind::Probability, 0, 1}}; }
  // Listen update: Bayes on the observation, then the tiger's move.
  static double listen_update(const TigerParams& p, double p_left, bool heard_left);
  static double prob_heard_left(const TigerParams& p, double p_left);

 private:
  TigerParams params_;
  double p_left_ = 0.5;
};

// Exact finite-horizon DP with steps-to-go over alpha vectors (two hidden states, so each
// value function is the upper envelope of lines in b = P(left); pruning is exact).
class TigerAlphaSolver final : public BayesSolver {
 public:
  struct Alpha {
    double left, right;  // value if the tiger is left / right
    int action;
    double at(double b) const { return b * left + (1 - b) * right; }
  };
  explicit TigerAlphaSolver(TigerParams params) : params_(params) {}
  std::string name() const override { return "finite_horizon_alpha"; }
  void solve() override;
  double initial_value() const override { return value(0.5, params_.horizon); }
  std::unique_ptr<BeliefFilter> make_filter() const override { return std::make_unique<TigerFilter>(params_); }
  int act(const Eigen::VectorXd& belief, int steps_to_go) const override;
  nlohmann::json info() const override;
  double value(double p_left, int steps_to_go) const;
  // Keeps only the lines that are maximal somewhere on [0, 1].
  static std::vector<Alpha> prune(std::vector<Alpha> lines);

 private:
  const Alpha& best(double p_left, int steps_to_go) const;
  TigerParams params_;
  std::vector<std::vector<Alpha>> stages_;  // stages_[k]: steps-to-go k (k = 0 is empty)
};

// The authors' stationary (infinite-horizon) value iteration on a belief grid with linear
// interpolation; a cross-check that ignores the horizon.
class TigerGridSolver final : public BayesSolver {
 public:
  TigerGridSolver(TigerParams params, int grid = 10001, int max_iterations = 200, double tol = 1e-5)
      : params_(params), grid_(grid), max_iterations_(max_iterations), tol_(tol) {}
  std::string name() const override { return "stationary_grid_vi"; }
  void solve() override;
  double initial_value() const override { return interpolate(0.5); }
  std::unique_ptr<BeliefFilter> make_filter() const override { return std::make_unique<TigerFilter>(params_); }
  int act(const Eigen::VectorXd& belief, int steps_to_go) const override;
  nlohmann::json info() const override;

 private:
  double interpolate(double b) const;
  Eigen::Vector3d q_values(double b) const;
  TigerParams params_;
  int grid_, max_iterations_;
  double tol_;
  int iterations_ = 0;
  double residual_ = 0;
  Eigen::VectorXd v_;
};

void register_tiger_tasks();

}  // namespace metarl
