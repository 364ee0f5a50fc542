#pragma once
// The template task of docs/adding-a-task.md: guess a biased coin. Each episode draws the
// coin's bias theta from {low, high} (each with probability 1/2); at every step the agent
// calls heads (action 0) or tails (action 1), the coin is flipped, the agent sees the flip
// (one-hot: heads, tails) and is paid 1 for a right call, else 0. T steps (the horizon ends
// the episode). Belief: P(theta = high | flips so far). It has no Bayes-optimal solver, on
// purpose: eval, analyse and bayes then say what they skip (calls do not change what is
// learned, so the Bayes-optimal policy is the greedy one; a solver is the doc's exercise).
#include "envs/common/belief.h"
#include "envs/common/env.h"

namespace metarl {

struct CoinParams {
  double low = 0.2, high = 0.8;  // P(heads) of the two coins
  int horizon = 20;
  static constexpr int kHeads = 0, kTails = 1;
};

class CoinTask final : public Task {
 public:
  explicit CoinTask(CoinParams params);
  const TaskSpec& spec() const override { return spec_; }
  std::unique_ptr<Env> make_env() const override;
  std::vector<std::unique_ptr<BayesSolver>> make_solvers() const override { return {}; }  // none (see above)
  std::unique_ptr<BeliefFilter> make_filter() const override;
  nlohmann::json to_json() const override;

 private:
  CoinParams params_;
  TaskSpec spec_;
};

class CoinEnv final : public Env {
 public:
  CoinEnv(TaskSpec spec, CoinParams params) : spec_(std::move(spec)), params_(params) {}
  const TaskSpec& spec() const override { return spec_; }
  void reset(Rng& rng, float* obs) override;
  StepResult step(const Action& action, Rng& rng, float* obs) override;
  int t() const override { return t_; }
  std::unique_ptr<Env> clone() const override { return std::make_unique<CoinEnv>(*this); }
  Eigen::VectorXd hidden_state() const override { return Eigen::VectorXd::Constant(1, theta_); }
  Eigen::VectorXd expected_rewards() const override;  // (theta, 1 - theta)

 private:
  TaskSpec spec_;
  CoinParams params_;
  double theta_ = 0.5;
  int t_ = 0;
};

class CoinFilter final : public BeliefFilter {
 public:
  explicit CoinFilter(CoinParams params) : params_(params) {}
  void reset() override { p_high_ = 0.5; }
  // The flip is in `obs`; the reward follows from it and the call, so it adds nothing.
  void update(const Action& action, const float* obs, double reward) override;
  Eigen::VectorXd belief() const override { return Eigen::VectorXd::Constant(1, p_high_); }
  Eigen::VectorXd expected_rewards() const override;
  BeliefLayout layout() const override { return {{BeliefSegment::Kind::Probability, 0, 1}}; }

 private:
  CoinParams params_;
  double p_high_ = 0.5;
};

void register_coin_tasks();

}  // namespace metarl
