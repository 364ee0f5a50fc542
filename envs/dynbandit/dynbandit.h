#pragma once
// Dynamic two-armed bandit (method §1.2): arm a has a hidden state s_a in {0, 1}, initial
// states uniform; pulling a gives r ~ Bernoulli(p_a[s_a]); after the reward every arm moves
// with its symmetric transition matrix ((stay_a, 1 - stay_a), (1 - stay_a, stay_a)).
// Belief convention, stated once: b_a = P(s_a = 0 | history), state 0 being the first
// listed (p1_s0 / p2_s0).
#include <vector>

#include "envs/common/belief.h"
#include "envs/common/env.h"

namespace metarl {

struct DynBanditParams {
  double p[2][2] = {{0.1, 0.9}, {0.1, 0.9}};  // p[arm][state]
  double stay[2] = {0.9, 0.9};
  int horizon = 300;
};

class DynBanditTask final : public Task {
 public:
  explicit DynBanditTask(DynBanditParams params);
  const TaskSpec& spec() const override { return spec_; }
  std::unique_ptr<Env> make_env() const override;
  std::vector<std::unique_ptr<BayesSolver>> make_solvers() const override;
  std::unique_ptr<BeliefFilter> make_filter() const override;
  nlohmann::json to_json() const override;

 private:
  DynBanditParams params_;
  TaskSpec spec_;
};

class DynBanditEnv final : public Env {
 public:
  DynBanditEnv(TaskSpec spec, DynBanditParams params) : spec_(std::move(spec)), params_(params) {}
  const TaskSpec& spec() const override { return spec_; }
  void reset(Rng& rng, float* obs) override;
  StepResult step(const Action& action, Rng& rng, float* obs) override;
  int t() const override { return t_; }
  std::unique_ptr<Env> clone() const override { return std::make_unique<DynBanditEnv>(*this); }
  Eigen::VectorXd hidden_state() const override;  // (s_1, s_2)
  Eigen::VectorXd expected_rewards() const override;

 private:
  TaskSpec spec_;
  DynBanditParams params_;
  int state_[2] = {0, 0};
  int t_ = 0;
};

class DynBanditFilter final : public BeliefFilter {
 public:
  explicit DynBanditFilter(DynBanditParams params) : params_(params) {}
  void reset() override { b_ = Eigen::Vector2d::Constant(0.5); }
  void update(const Action& action, const float* obs, double reward) override;
  Eigen::VectorXd belief() const override { return b_; }
  Eigen::VectorXd expected_rewards() const override;
  BeliefLayout layout() const override { return {{BeliefSegment::Kind::Probability, 0, 2}}; }
  // One transition of the belief: Bayes on the pulled arm's reward, then every arm's move.
  static Eigen::Vector2d next(const DynBanditParams& p, const Eigen::Vector2d& b, int arm, bool rewarded);
  static double prob_reward(const DynBanditParams& p, const Eigen::Vector2d& b, int arm);

 private:
  DynBanditParams params_;
  Eigen::Vector2d b_ = Eigen::Vector2d::Constant(0.5);
};

// Finite-horizon value iteration with steps-to-go on a grid x grid belief grid with
// bilinear interpolation (the reference); successor weights are precomputed once.
class DynBanditGridSolver final : public BayesSolver {
 public:
  DynBanditGridSolver(DynBanditParams params, int grid = 101) : params_(params), grid_(grid) {}
  std::string name() const override { return "finite_horizon_grid_vi"; }
  void solve() override;
  double initial_value() const override { return value(Eigen::Vector2d::Constant(0.5), params_.horizon); }
  std::unique_ptr<BeliefFilter> make_filter() const override { return std::make_unique<DynBanditFilter>(params_); }
  int act(const Eigen::VectorXd& belief, int steps_to_go) const override;
  nlohmann::json info() const override { return {{"grid", grid_}, {"stages", params_.horizon}}; }
  ResourceEstimate estimate() const override;
  double value(const Eigen::Vector2d& b, int steps_to_go) const;

 private:
  double interpolate(const std::vector<double>& v, const Eigen::Vector2d& b) const;
  double q(const Eigen::Vector2d& b, int arm, int steps_to_go) const;
  DynBanditParams params_;
  int grid_;
  std::vector<std::vector<double>> v_;  // v_[k]: grid values with k steps to go
};

void register_dynbandit_tasks();

}  // namespace metarl
