#pragma once
// Two-armed Bernoulli bandit (method §1.1): theta_a ~ Beta(1, 1) per episode, T pulls, no
// observation. Belief convention, stated once: (n_1, s_1, n_2, s_2) = (pulls of arm 1,
// rewarded pulls of arm 1, pulls of arm 2, rewarded pulls of arm 2).
#include <vector>

#include "envs/common/belief.h"
#include "envs/common/env.h"

namespace metarl {

struct BanditParams {
  int horizon = 40;
};

class BanditTask final : public Task {
 public:
  explicit BanditTask(BanditParams params);
  const TaskSpec& spec() const override { return spec_; }
  std::unique_ptr<Env> make_env() const override;
  std::vector<std::unique_ptr<BayesSolver>> make_solvers() const override;
  std::unique_ptr<BeliefFilter> make_filter() const override;
  nlohmann::json to_json() const override { return {{"name", "bandit"}, {"horizon", params_.horizon}}; }

 private:
  BanditParams params_;
  TaskSpec spec_;
};

class BanditEnv final : public Env {
 public:
  BanditEnv(TaskSpec spec, BanditParams params) : spec_(std::move(spec)), params_(params) {}
  const TaskSpec& spec() const override { return spec_; }
  void reset(Rng& rng, float* obs) override;
  StepResult step(const Action& action, Rng& rng, float* obs) override;
  int t() const override { return t_; }
  std::unique_ptr<Env> clone() const override { return std::make_unique<BanditEnv>(*this); }
  Eigen::VectorXd hidden_state() const override;  // (theta_1, theta_2)
  Eigen::VectorXd expected_rewards() const override { return hidden_state(); }

 private:
  TaskSpec spec_;
  BanditParams params_;
  double theta_[2] = {0.5, 0.5};
  int t_ = 0;
};

// Posterior mean of arm a's success probability under Beta(1, 1): (s + 1) / (n + 2).
double bandit_posterior_mean(const Eigen::VectorXd& counts, int arm);

class BanditFilter final : public BeliefFilter {
 public:
  void reset() override { counts_.setZero(); }
  void update(const Action& action, const float* obs, double reward) override;
  Eigen::VectorXd belief() const override { return counts_; }
  Eigen::VectorXd expected_rewards() const override {
    return Eigen::Vector2d(bandit_posterior_mean(counts_, 0), bandit_posterior_mean(counts_, 1));
  }
  BeliefLayout layout() const override { return {{BeliefSegment::Kind::BanditCounts, 0, 4}}; }

 private:
  Eigen::Vector4d counts_ = Eigen::Vector4d::Zero();
};

// Exact finite-horizon DP over (counts, steps-to-go): the reference Bayes-optimal agent.
class BanditDPSolver final : public BayesSolver {
 public:
  explicit BanditDPSolver(BanditParams params) : params_(params) {}
  std::string name() const override { return "finite_horizon_dp"; }
  void solve() override;
  double initial_value() const override { return value_.empty() ? 0.0 : value_[0]; }
  std::optional<double> expected_episode_return() const override {
    return value_.empty() ? std::nullopt : std::optional<double>(expected_return_);
  }
  std::unique_ptr<BeliefFilter> make_filter() const override { return std::make_unique<BanditFilter>(); }
  int act(const Eigen::VectorXd& belief, int steps_to_go) const override;
  nlohmann::json info() const override;
  ResourceEstimate estimate() const override;
  // V at successes/failures (s1, f1, s2, f2) with T - (s1+f1+s2+f2) steps to go.
  double value(int s1, int f1, int s2, int f2) const;

 private:
  size_t index(int s1, int f1, int s2, int f2) const;
  double q(int s1, int f1, int s2, int f2, int arm) const;
  // One Bellman backup of `arm` at these counts over a table of successor values (0 past T).
  double backup(const std::vector<double>& table, double gamma, int s1, int f1, int s2, int f2, int arm) const;
  int best_arm(int s1, int f1, int s2, int f2) const { return q(s1, f1, s2, f2, 1) > q(s1, f1, s2, f2, 0) ? 1 : 0; }
  BanditParams params_;
  std::vector<double> value_;
  double expected_return_ = 0.0;  // undiscounted, of the policy act() plays
  size_t states_ = 0;
};

// Gittins index of a Beta(a, b) arm: the retirement reward per step at which playing the
// arm (with the option to retire forever) and retiring are worth the same, found by
// bisection over a DP truncated `truncation` pulls ahead.
double gittins_index(double a, double b, double gamma, int truncation, double tol = 1e-7);

// The Gittins-index policy (what the paper used), its value computed exactly over the
// finite horizon by policy evaluation over counts.
class BanditGittinsSolver final : public BayesSolver {
 public:
  explicit BanditGittinsSolver(BanditParams params, int truncation = 300) : params_(params), truncation_(truncation) {}
  std::string name() const override { return "gittins_index"; }
  void solve() override;
  double initial_value() const override { return value_; }
  std::unique_ptr<BeliefFilter> make_filter() const override { return std::make_unique<BanditFilter>(); }
  int act(const Eigen::VectorXd& belief, int steps_to_go) const override;
  nlohmann::json info() const override;
  ResourceEstimate estimate() const override;

 private:
  double index_of(int s, int f) const { return index_[static_cast<size_t>(s) * (params_.horizon + 1) + f]; }
  double evaluate(int s1, int f1, int s2, int f2, int steps, std::vector<double>& memo) const;
  BanditParams params_;
  int truncation_;
  std::vector<double> index_;  // index_[s * (T + 1) + f] for s + f <= T
  double value_ = 0;
};

void register_bandit_tasks();

}  // namespace metarl
