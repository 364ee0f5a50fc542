// Belief filter and Bayes-optimal solvers of the Bernoulli bandit (method §1.1, §2).
#include <algorithm>
#include <cmath>
#include <cstdio>

#include "core/error.h"
#include "envs/bandit/bandit.h"

namespace metarl {
namespace {
constexpr double kGamma = kPaperDiscount;  // defined once, in env.h
}

void BanditFilter::update(const Action& action, const float* /*obs*/, double reward) {
  counts_(2 * action.index) += 1.0;
  counts_(2 * action.index + 1) += reward > 0.5 ? 1.0 : 0.0;
}

double bandit_posterior_mean(const Eigen::VectorXd& counts, int arm) {
  return (counts(2 * arm + 1) + 1.0) / (counts(2 * arm) + 2.0);
}

// ---- exact DP ----

size_t BanditDPSolver::index(int s1, int f1, int s2, int f2) const {
  const size_t n = static_cast<size_t>(params_.horizon) + 1;
  return ((static_cast<size_t>(s1) * n + f1) * n + s2) * n + f2;
}

double BanditDPSolver::value(int s1, int f1, int s2, int f2) const {
  if (value_.empty()) throw Error("BanditDPSolver: solve() was not called");
  if (s1 + f1 + s2 + f2 >= params_.horizon) return 0.0;
  return value_[index(s1, f1, s2, f2)];
}

double BanditDPSolver::backup(const std::vector<double>& table, double gamma, int s1, int f1, int s2, int f2,
                              int arm) const {
  auto at = [&](int a, int b, int c, int d) {
    return a + b + c + d >= params_.horizon ? 0.0 : table[index(a, b, c, d)];
  };
  const double p = arm == 0 ? (s1 + 1.0) / (s1 + f1 + 2.0) : (s2 + 1.0) / (s2 + f2 + 2.0);
  const double win = arm == 0 ? at(s1 + 1, f1, s2, f2) : at(s1, f1, s2 + 1, f2);
  const double lose = arm == 0 ? at(s1, f1 + 1, s2, f2) : at(s1, f1, s2, f2 + 1);
  return p * (1.0 + gamma * win) + (1 - p) * gamma * lose;
}

double BanditDPSolver::q(int s1, int f1, int s2, int f2, int arm) const {
  if (value_.empty()) throw Error("BanditDPSolver: solve() was not called");
  return backup(value_, kGamma, s1, f1, s2, f2, arm);
}

// Two tables of (T+1)^4 doubles (values, undiscounted returns); measured 2.1e-8 s an entry.
ResourceEstimate BanditDPSolver::estimate() const {
  const double n4 = std::pow(params_.horizon + 1.0, 4);
  char detail[96];
  std::snprintf(detail, sizeof detail, "two tables of (T+1)^4 = %.3g count states, 8 bytes each", n4);
  return {16 * n4, 2.1e-8 * n4, detail};
}

void BanditDPSolver::solve() {
  const int T = params_.horizon;
  const size_t n = static_cast<size_t>(T) + 1;
  value_.assign(n * n * n * n, 0.0);
  states_ = 0;
  // Fill by decreasing number of pulls: successors have one pull more.
  for (int t = T - 1; t >= 0; --t)
    for (int s1 = 0; s1 <= t; ++s1)
      for (int f1 = 0; s1 + f1 <= t; ++f1)
        for (int s2 = 0; s1 + f1 + s2 <= t; ++s2) {
          const int f2 = t - s1 - f1 - s2;
          value_[index(s1, f1, s2, f2)] = std::max(q(s1, f1, s2, f2, 0), q(s1, f1, s2, f2, 1));
          ++states_;
        }
  // The undiscounted return of the same policy, by the same backward pass over counts: the
  // solved criterion (method §1.8) is on undiscounted episode returns.
  std::vector<double> undiscounted(n * n * n * n, 0.0);
  for (int t = T - 1; t >= 0; --t)
    for (int s1 = 0; s1 <= t; ++s1)
      for (int f1 = 0; s1 + f1 <= t; ++f1)
        for (int s2 = 0; s1 + f1 + s2 <= t; ++s2) {
          const int f2 = t - s1 - f1 - s2;
          undiscounted[index(s1, f1, s2, f2)] = backup(undiscounted, 1.0, s1, f1, s2, f2, best_arm(s1, f1, s2, f2));
        }
  expected_return_ = undiscounted[0];
}

int BanditDPSolver::act(const Eigen::VectorXd& b, int /*steps_to_go*/) const {
  // The counts fix the steps to go (T minus pulls so far).
  const int s1 = static_cast<int>(b(1)), f1 = static_cast<int>(b(0) - b(1));
  const int s2 = static_cast<int>(b(3)), f2 = static_cast<int>(b(2) - b(3));
  return best_arm(s1, f1, s2, f2);
}

nlohmann::json BanditDPSolver::info() const { return {{"horizon", params_.horizon}, {"states", states_}}; }

// ---- Gittins index ----

double gittins_index(double a, double b, double gamma, int truncation, double tol) {
  // Value of the arm with a retirement option worth lambda / (1 - gamma); at the truncation
  // depth the arm is valued by its posterior mean forever.
  std::vector<double> next(truncation + 2), cur(truncation + 2);
  auto continue_value = [&](double lambda) {
    const double retire = lambda / (1 - gamma);
    for (int j = 0; j <= truncation; ++j) {  // depth `truncation`: j successes
      const double p = (a + j) / (a + b + truncation);
      next[j] = std::max(retire, p / (1 - gamma));
    }
    for (int depth = truncation - 1; depth >= 0; --depth) {
      for (int j = 0; j <= depth; ++j) {
        const double p = (a + j) / (a + b + depth);
        const double play = p * (1 + gamma * next[j + 1]) + (1 - p) * gamma * next[j];
        cur[j] = depth == 0 ? play : std::max(retire, play);
      }
      std::swap(cur, next);
    }
    return next[0];  // playing at least once
  };
  double lo = a / (a + b), hi = 1.0;  // the index is at least the mean
  while (hi - lo > tol) {
    const double mid = 0.5 * (lo + hi);
    if (continue_value(mid) > mid / (1 - gamma))
      lo = mid;
    else
      hi = mid;
  }
  return 0.5 * (lo + hi);
}

// (T+1)(T+2)/2 indices, each a bisection over a DP truncated `truncation` pulls ahead
// (measured 1.4 ms an index at 300), then policy evaluation over a (T+1)^4 memo.
ResourceEstimate BanditGittinsSolver::estimate() const {
  const double n = params_.horizon + 1.0, indices = n * (n + 1) / 2;
  const double per_index = 1.4e-3 * std::pow(truncation_ / 300.0, 2);
  char detail[96];
  std::snprintf(detail, sizeof detail, "%.3g indices, a (T+1)^4 = %.3g entry memo", indices, std::pow(n, 4));
  return {8 * std::pow(n, 4), indices * per_index + 2.1e-8 * std::pow(n, 4), detail};
}

void BanditGittinsSolver::solve() {
  const int T = params_.horizon;
  index_.assign(static_cast<size_t>(T + 1) * (T + 1), 0.0);
  for (int s = 0; s <= T; ++s)
    for (int f = 0; s + f <= T; ++f)
      index_[static_cast<size_t>(s) * (T + 1) + f] = gittins_index(s + 1.0, f + 1.0, kGamma, truncation_);
  const size_t n = static_cast<size_t>(T) + 1;
  std::vector<double> memo(n * n * n * n, NAN);
  value_ = evaluate(0, 0, 0, 0, T, memo);
}

int BanditGittinsSolver::act(const Eigen::VectorXd& b, int /*steps_to_go*/) const {
  if (index_.empty()) throw Error("BanditGittinsSolver: solve() was not called");
  const int s1 = static_cast<int>(b(1)), f1 = static_cast<int>(b(0) - b(1));
  const int s2 = static_cast<int>(b(3)), f2 = static_cast<int>(b(2) - b(3));
  return index_of(s2, f2) > index_of(s1, f1) ? 1 : 0;
}

double BanditGittinsSolver::evaluate(int s1, int f1, int s2, int f2, int steps, std::vector<double>& memo) const {
  if (steps == 0) return 0.0;
  const size_t n = static_cast<size_t>(params_.horizon) + 1;
  double& m = memo[((static_cast<size_t>(s1) * n + f1) * n + s2) * n + f2];
  if (!std::isnan(m)) return m;
  Eigen::Vector4d b(s1 + f1, s1, s2 + f2, s2);
  const int arm = act(b, steps);
  const double p = arm == 0 ? (s1 + 1.0) / (s1 + f1 + 2.0) : (s2 + 1.0) / (s2 + f2 + 2.0);
  const double win =
      arm == 0 ? evaluate(s1 + 1, f1, s2, f2, steps - 1, memo) : evaluate(s1, f1, s2 + 1, f2, steps - 1, memo);
  const double lose =
      arm == 0 ? evaluate(s1, f1 + 1, s2, f2, steps - 1, memo) : evaluate(s1, f1, s2, f2 + 1, steps - 1, memo);
  m = p * (1 + kGamma * win) + (1 - p) * kGamma * lose;
  return m;
}

nlohmann::json BanditGittinsSolver::info() const {
  return {{"discount", kGamma},
          {"truncation", truncation_},
          {"indices", (params_.horizon + 1) * (params_.horizon + 2) / 2}};
}

}  // namespace metarl
