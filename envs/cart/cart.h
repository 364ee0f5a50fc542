#pragma once
// Latent goal cart (method §1.6): goal g in {-1, +1} uniform, x_0 ~ U(-0.1, 0.1), T = 30.
// Action a in R; v = clip(a, -1, 1); x' = clip(x + 0.1 v, -2, 2);
// r = -(x' - g)^2 - 0.01 a^2 + eps, eps ~ N(0, 0.1^2); observation x'.
// Filter state convention, stated once: (P(g = +1 | history), x), the belief and the
// position the policy needs.
#include <algorithm>
#include <vector>

#include "envs/common/belief.h"
#include "envs/common/env.h"

namespace metarl {

struct CartParams {
  int horizon = 30;
  double noise = 0.1;  // reward noise standard deviation
  static constexpr double kStep = 0.1, kLimit = 2.0, kActionCost = 0.01, kStart = 0.1;
  static double next_x(double x, double a) {
    const double v = std::clamp(a, -1.0, 1.0);
    return std::clamp(x + kStep * v, -kLimit, kLimit);
  }
  static double mean_reward(double x_next, double a, double goal) {
    return -(x_next - goal) * (x_next - goal) - kActionCost * a * a;
  }
};

class CartTask final : public Task {
 public:
  explicit CartTask(CartParams params);
  const TaskSpec& spec() const override { return spec_; }
  std::unique_ptr<Env> make_env() const override;
  std::vector<std::unique_ptr<BayesSolver>> make_solvers() const override;
  std::unique_ptr<BeliefFilter> make_filter() const override;
  nlohmann::json to_json() const override;

 private:
  CartParams params_;
  TaskSpec spec_;
};

class CartEnv final : public Env {
 public:
  CartEnv(TaskSpec spec, CartParams params) : spec_(std::move(spec)), params_(params) {}
  const TaskSpec& spec() const override { return spec_; }
  void reset(Rng& rng, float* obs) override;
  StepResult step(const Action& action, Rng& rng, float* obs) override;
  int t() const override { return t_; }
  std::unique_ptr<Env> clone() const override { return std::make_unique<CartEnv>(*this); }
  Eigen::VectorXd hidden_state() const override;  // (g, x)
  // Box actions: E[r | state, a] is given by expected_reward(a); this is empty.
  Eigen::VectorXd expected_rewards() const override { return {}; }
  double expected_reward(const Action& action) const override;

 private:
  TaskSpec spec_;
  CartParams params_;
  double goal_ = 1.0, x_ = 0.0;
  int t_ = 0;
};

class CartFilter final : public BeliefFilter {
 public:
  explicit CartFilter(CartParams params) : params_(params) {}
  void reset() override { b_ = 0.5; }
  void observe_initial(const float* obs) override { x_ = obs[0]; }
  void update(const Action& action, const float* obs, double reward) override;
  Eigen::VectorXd belief() const override { return Eigen::Vector2d(b_, x_); }
  Eigen::VectorXd expected_rewards() const override { return {}; }
  BeliefLayout layout() const override {
    return {{BeliefSegment::Kind::Probability, 0, 1}, {BeliefSegment::Kind::Observed, 1, 1}};
  }
  // P(g = +1) after reward r at position x_next with action a, from prior b.
  static double posterior(const CartParams& p, double b, double x_next, double a, double r);

 private:
  CartParams params_;
  double b_ = 0.5, x_ = 0.0;
};

// Gauss-Hermite nodes and weights for E[f(Z)], Z ~ N(0, 1) (Golub-Welsch).
void gauss_hermite(int n, std::vector<double>& nodes, std::vector<double>& weights);

// Finite-horizon value iteration with steps-to-go over a (belief x position) grid with
// bilinear interpolation, Gauss-Hermite quadrature over the reward noise and a grid of
// actions in [-1, 1] (larger |a| only costs more).
class CartGridSolver final : public BayesSolver {
 public:
  struct Grid {
    int beliefs = 101, positions = 81, actions = 21, quadrature = 10;
  };
  CartGridSolver(CartParams params, Grid grid) : params_(params), grid_(grid) {}
  explicit CartGridSolver(CartParams params) : CartGridSolver(params, Grid{}) {}
  std::string name() const override { return "finite_horizon_grid_vi"; }
  void solve() override;
  // Averaged over the start distribution x_0 ~ U(-0.1, 0.1).
  double initial_value() const override;
  std::unique_ptr<BeliefFilter> make_filter() const override { return std::make_unique<CartFilter>(params_); }
  int act(const Eigen::VectorXd& belief, int steps_to_go) const override;
  void act_continuous(const Eigen::VectorXd& belief, int steps_to_go, float* action) const override;
  nlohmann::json info() const override;
  ResourceEstimate estimate() const override;
  double value(double b, double x, int steps_to_go) const;

 private:
  double interpolate(const std::vector<double>& v, double b, double x) const;
  double q(double b, double x, double a, const std::vector<double>& next) const;
  double action_value(int i) const { return -1.0 + 2.0 * i / (grid_.actions - 1); }
  int best_action(double b, double x, int steps_to_go) const;
  CartParams params_;
  Grid grid_;
  std::vector<double> nodes_, weights_;
  std::vector<std::vector<double>> v_;  // v_[k][ib * positions + ix]
};

void register_cart_tasks();

}  // namespace metarl
