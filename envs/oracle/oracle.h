#pragma once
// Oracle bandit (method §1.5): 11 arms, T = 6. Target k drawn uniformly from `targets`
// (subset of 1..10). Arms 1..10 (actions 0..9) pay 5 if the target, else 1; arm 11
// (action 10), the oracle, pays 0.1 k. No observation. Belief: P(k = j | history), j = 1..10.
#include <vector>

#include "envs/common/belief.h"
#include "envs/common/env.h"

namespace metarl {

struct OracleParams {
  std::vector<int> targets = {1, 2, 3, 4, 5, 6, 7, 8, 9, 10};
  int horizon = 6;
  static constexpr int kArms = 10;
  static constexpr int kOracle = 10;  // action index of the oracle arm
  static double reward(int target, int action) {
    if (action == kOracle) return 0.1 * target;
    return action + 1 == target ? 5.0 : 1.0;
  }
};

class OracleTask final : public Task {
 public:
  explicit OracleTask(OracleParams params);
  const TaskSpec& spec() const override { return spec_; }
  std::unique_ptr<Env> make_env() const override;
  std::vector<std::unique_ptr<BayesSolver>> make_solvers() const override;
  std::unique_ptr<BeliefFilter> make_filter() const override;
  nlohmann::json to_json() const override;

 private:
  OracleParams params_;
  TaskSpec spec_;
};

class OracleEnv final : public Env {
 public:
  OracleEnv(TaskSpec spec, OracleParams params) : spec_(std::move(spec)), params_(std::move(params)) {}
  const TaskSpec& spec() const override { return spec_; }
  void reset(Rng& rng, float* obs) override;
  StepResult step(const Action& action, Rng& rng, float* obs) override;
  int t() const override { return t_; }
  std::unique_ptr<Env> clone() const override { return std::make_unique<OracleEnv>(*this); }
  Eigen::VectorXd hidden_state() const override { return Eigen::VectorXd::Constant(1, target_); }  // k
  Eigen::VectorXd expected_rewards() const override;

 private:
  TaskSpec spec_;
  OracleParams params_;
  int target_ = 1;
  int t_ = 0;
};

class OracleFilter final : public BeliefFilter {
 public:
  explicit OracleFilter(OracleParams params) : params_(std::move(params)) {}
  void reset() override;
  void update(const Action& action, const float* obs, double reward) override;
  Eigen::VectorXd belief() const override { return b_; }
  Eigen::VectorXd expected_rewards() const override;
  BeliefLayout layout() const override { return {{BeliefSegment::Kind::UniformSubset, 0, OracleParams::kArms}}; }

 private:
  OracleParams params_;
  Eigen::VectorXd b_ = Eigen::VectorXd::Zero(OracleParams::kArms);
};

// Exhaustive finite-horizon search over posteriors. Rewards are deterministic given k, so
// every posterior is uniform on a subset of the targets: the DP runs over (subset,
// steps-to-go), all 2^10 x T of them, and so verifies (rather than assumes) oracle-first.
class OracleSolver final : public BayesSolver {
 public:
  explicit OracleSolver(OracleParams params) : params_(std::move(params)) {}
  std::string name() const override { return "exhaustive_posterior_dp"; }
  void solve() override;
  double initial_value() const override;
  std::unique_ptr<BeliefFilter> make_filter() const override { return std::make_unique<OracleFilter>(params_); }
  int act(const Eigen::VectorXd& belief, int steps_to_go) const override;
  nlohmann::json info() const override { return {{"subsets", 1 << OracleParams::kArms}, {"horizon", params_.horizon}}; }
  // A table of 2^10 values per stage; 11 actions a subset, each a sum over the subset.
  ResourceEstimate estimate() const override {
    const double entries = (params_.horizon + 1.0) * ((1 << OracleParams::kArms) + 1);
    return {8 * entries, 2e-7 * entries, std::to_string(params_.horizon) + " stages x 1025 subsets"};
  }
  // Q(subset, action) with `steps_to_go` steps left.
  double q(unsigned subset, int action, int steps_to_go) const;
  double value(unsigned subset, int steps_to_go) const;
  static unsigned subset_of(const Eigen::VectorXd& belief);

 private:
  OracleParams params_;
  std::vector<std::vector<double>> v_;  // v_[k][subset]
};

void register_oracle_tasks();

}  // namespace metarl
