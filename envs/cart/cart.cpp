#include "envs/cart/cart.h"

#include <cmath>

#include "core/error.h"
#include "envs/common/registry.h"

namespace metarl {
namespace {
constexpr double kGamma = kPaperDiscount;  // defined once, in env.h
}

CartTask::CartTask(CartParams params) : params_(params) {
  spec_.name = "latent_goal_cart";
  spec_.id = task_string(to_json());
  spec_.obs_dim = 1;
  spec_.obs_low = -CartParams::kLimit;
  spec_.obs_high = CartParams::kLimit;
  spec_.action.discrete = false;
  spec_.action.low = {-1.0};
  spec_.action.high = {1.0};
  spec_.horizon = params.horizon;
  // For actions inside the box and noise within 10 standard deviations.
  spec_.reward_min = -9.0 - CartParams::kActionCost - 10 * params.noise;
  spec_.reward_max = 10 * params.noise;
  spec_.reward_likelihood = Likelihood::Gaussian;
  spec_.obs_likelihood = Likelihood::Gaussian;
  spec_.action_names = {"velocity"};
}

nlohmann::json CartTask::to_json() const {
  return {{"name", "latent_goal_cart"}, {"horizon", params_.horizon}, {"noise", params_.noise}};
}

std::unique_ptr<Env> CartTask::make_env() const { return std::make_unique<CartEnv>(spec_, params_); }

std::vector<std::unique_ptr<BayesSolver>> CartTask::make_solvers() const {
  std::vector<std::unique_ptr<BayesSolver>> out;
  out.push_back(std::make_unique<CartGridSolver>(params_));
  return out;
}

void CartEnv::reset(Rng& rng, float* obs) {
  goal_ = rng.bernoulli(0.5) ? 1.0 : -1.0;
  x_ = rng.uniform(-CartParams::kStart, CartParams::kStart);
  t_ = 0;
  obs[0] = static_cast<float>(x_);
}

StepResult CartEnv::step(const Action& action, Rng& rng, float* obs) {
  StepResult r;
  ++t_;
  const double a = action.values[0];
  x_ = CartParams::next_x(x_, a);
  r.reward = CartParams::mean_reward(x_, a, goal_) + params_.noise * rng.normal();
  obs[0] = static_cast<float>(x_);
  r.terminated = t_ >= params_.horizon;  // the horizon is part of the task (method §3.4)
  return r;
}

Eigen::VectorXd CartEnv::hidden_state() const { return Eigen::Vector2d(goal_, x_); }

double CartEnv::expected_reward(const Action& action) const {
  const double a = action.values[0];
  return CartParams::mean_reward(CartParams::next_x(x_, a), a, goal_);
}

double CartFilter::posterior(const CartParams& p, double b, double x_next, double a, double r) {
  if (b <= 0.0 || b >= 1.0) return b;
  const double mu_plus = CartParams::mean_reward(x_next, a, 1.0), mu_minus = CartParams::mean_reward(x_next, a, -1.0);
  const double log_lr = ((r - mu_minus) * (r - mu_minus) - (r - mu_plus) * (r - mu_plus)) / (2 * p.noise * p.noise);
  const double logit = std::log(b) - std::log1p(-b) + log_lr;
  return logit >= 0 ? 1.0 / (1.0 + std::exp(-logit)) : std::exp(logit) / (1.0 + std::exp(logit));
}

void CartFilter::update(const Action& action, const float* obs, double reward) {
  const double a = action.values[0];
  b_ = posterior(params_, b_, obs[0], a, reward);
  x_ = obs[0];
}

void gauss_hermite(int n, std::vector<double>& nodes, std::vector<double>& weights) {
  // Jacobi matrix of the probabilists' Hermite polynomials: off-diagonal sqrt(k).
  Eigen::MatrixXd J = Eigen::MatrixXd::Zero(n, n);
  for (int k = 1; k < n; ++k) J(k, k - 1) = J(k - 1, k) = std::sqrt(static_cast<double>(k));
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(J);
  nodes.resize(n);
  weights.resize(n);
  for (int i = 0; i < n; ++i) {
    nodes[i] = eig.eigenvalues()(i);
    weights[i] = eig.eigenvectors()(0, i) * eig.eigenvectors()(0, i);
  }
}

// ---- grid value iteration ----

double CartGridSolver::interpolate(const std::vector<double>& v, double b, double x) const {
  const int nb = grid_.beliefs, nx = grid_.positions;
  const double fb = std::clamp(b, 0.0, 1.0) * (nb - 1);
  const double fxp = (std::clamp(x, -CartParams::kLimit, CartParams::kLimit) + CartParams::kLimit) /
                     (2 * CartParams::kLimit) * (nx - 1);
  const int i = std::min(static_cast<int>(fb), nb - 2), j = std::min(static_cast<int>(fxp), nx - 2);
  const double u = fb - i, w = fxp - j;
  const double* row0 = v.data() + static_cast<size_t>(i) * nx;
  const double* row1 = row0 + nx;
  return (1 - u) * ((1 - w) * row0[j] + w * row0[j + 1]) + u * ((1 - w) * row1[j] + w * row1[j + 1]);
}

double CartGridSolver::q(double b, double x, double a, const std::vector<double>& next) const {
  const double xn = CartParams::next_x(x, a);
  const double mu_plus = CartParams::mean_reward(xn, a, 1.0), mu_minus = CartParams::mean_reward(xn, a, -1.0);
  double value = b * mu_plus + (1 - b) * mu_minus;
  if (next.empty()) return value;
  double future = 0;
  for (size_t k = 0; k < nodes_.size(); ++k) {
    const double eps = params_.noise * nodes_[k];
    const double b_plus = CartFilter::posterior(params_, b, xn, a, mu_plus + eps);
    const double b_minus = CartFilter::posterior(params_, b, xn, a, mu_minus + eps);
    future += weights_[k] * (b * interpolate(next, b_plus, xn) + (1 - b) * interpolate(next, b_minus, xn));
  }
  return value + kGamma * future;
}

// A beliefs x positions table per stage; each cell tries every action over the quadrature
// nodes (measured 8.5e-8 s a cell-action-node).
ResourceEstimate CartGridSolver::estimate() const {
  const double cells = static_cast<double>(grid_.beliefs) * grid_.positions, stages = params_.horizon;
  return {8 * cells * (stages + 1), 8.5e-8 * cells * stages * grid_.actions * grid_.quadrature,
          std::to_string(params_.horizon) + " stages x " + std::to_string(grid_.beliefs) + " x " +
              std::to_string(grid_.positions) + " cells x " + std::to_string(grid_.actions) + " actions x " +
              std::to_string(grid_.quadrature) + " nodes"};
}

void CartGridSolver::solve() {
  if (grid_.beliefs < 2 || grid_.positions < 2 || grid_.actions < 2 || grid_.quadrature < 1)
    throw Error("cart solver: every grid size must be >= 2 (quadrature >= 1)");
  gauss_hermite(grid_.quadrature, nodes_, weights_);
  const int nb = grid_.beliefs, nx = grid_.positions;
  v_.assign(params_.horizon + 1, std::vector<double>(static_cast<size_t>(nb) * nx, 0.0));
  Progress progress("solving the cart's grid value iteration", params_.horizon);
  for (int k = 1; k <= params_.horizon; ++k) {
    progress.update(k - 1);
    const std::vector<double> none;
    const auto& next = k == 1 ? none : v_[k - 1];
    for (int i = 0; i < nb; ++i)
      for (int j = 0; j < nx; ++j) {
        const double b = static_cast<double>(i) / (nb - 1);
        const double x = -CartParams::kLimit + 2 * CartParams::kLimit * j / (nx - 1);
        double best = -1e300;
        for (int ia = 0; ia < grid_.actions; ++ia) best = std::max(best, q(b, x, action_value(ia), next));
        v_[k][static_cast<size_t>(i) * nx + j] = best;
      }
  }
}

int CartGridSolver::best_action(double b, double x, int steps_to_go) const {
  if (v_.empty()) throw Error("CartGridSolver: solve() was not called");
  const int k = std::clamp(steps_to_go, 1, params_.horizon);
  const std::vector<double> none;
  const auto& next = k == 1 ? none : v_[k - 1];
  int best = 0;
  double best_q = -1e300;
  for (int ia = 0; ia < grid_.actions; ++ia) {
    const double v = q(b, x, action_value(ia), next);
    if (v > best_q) {
      best_q = v;
      best = ia;
    }
  }
  return best;
}

double CartGridSolver::value(double b, double x, int steps_to_go) const {
  if (steps_to_go <= 0) return 0.0;
  const int k = std::clamp(steps_to_go, 1, params_.horizon);
  const std::vector<double> none;
  return q(b, x, action_value(best_action(b, x, k)), k == 1 ? none : v_[k - 1]);
}

double CartGridSolver::initial_value() const {
  // x_0 ~ U(-0.1, 0.1): midpoint rule over 20 cells.
  double total = 0;
  const int n = 20;
  for (int i = 0; i < n; ++i)
    total += value(0.5, -CartParams::kStart + 2 * CartParams::kStart * (i + 0.5) / n, params_.horizon);
  return total / n;
}

int CartGridSolver::act(const Eigen::VectorXd& /*belief*/, int /*steps_to_go*/) const {
  throw std::logic_error("CartGridSolver: the cart has box actions; use act_continuous");
}

void CartGridSolver::act_continuous(const Eigen::VectorXd& belief, int steps_to_go, float* action) const {
  action[0] = static_cast<float>(action_value(best_action(belief(0), belief(1), steps_to_go)));
}

nlohmann::json CartGridSolver::info() const {
  return {{"beliefs", grid_.beliefs},
          {"positions", grid_.positions},
          {"actions", grid_.actions},
          {"quadrature", grid_.quadrature},
          {"stages", params_.horizon}};
}

void register_cart_tasks() {
  TaskFamily family;
  family.name = "latent_goal_cart";
  family.help = "Cart on a line with a hidden goal at -1 or +1, revealed only through noisy rewards";
  family.params = {{"horizon", TaskParam::Type::Int, 30, 1, 10000, false, false, "episode length T"},
                   {"noise", TaskParam::Type::Number, 0.1, 0.0, 10.0, true, false, "reward noise standard deviation"}};
  family.make = [](const nlohmann::json& j) {
    CartParams p;
    p.horizon = j.at("horizon").get<int>();
    p.noise = j.at("noise").get<double>();
    return std::make_shared<CartTask>(p);
  };
  register_task_family(family);
  register_task_variant({"cart", "latent_goal_cart()", -4.6});
}

std::unique_ptr<BeliefFilter> CartTask::make_filter() const { return std::make_unique<CartFilter>(params_); }

}  // namespace metarl
