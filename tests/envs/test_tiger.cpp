#include <gtest/gtest.h>

#include <cmath>
#include <functional>

#include "envs/common/evaluate.h"
#include "envs/common/registry.h"
#include "envs/tiger/tiger.h"

namespace metarl {
namespace {

constexpr double kGamma = 0.95;

// P(tiger left now | observations), by summing over every hidden path s_0..s_k.
double brute_force_posterior(const TigerParams& p, const std::vector<bool>& heard_left) {
  const int k = static_cast<int>(heard_left.size());
  double left = 0, total = 0;
  for (uint32_t path = 0; path < (1U << (k + 1)); ++path) {
    double w = 0.5;
    for (int t = 0; t <= k; ++t) {
      const bool s = (path >> t) & 1U;  // 1 = tiger left at step t
      if (t > 0) {
        const bool prev = (path >> (t - 1)) & 1U;
        w *= prev == s ? p.stay_prob : 1 - p.stay_prob;
      }
      if (t < k) w *= heard_left[t] == s ? p.accuracy : 1 - p.accuracy;
    }
    total += w;
    if ((path >> k) & 1U) left += w;
  }
  return left / total;
}

// Expectimax over the observation tree: the definition of the finite-horizon optimum.
double expectimax(const TigerParams& p, double b, int k) {
  if (k == 0) return 0.0;
  const double open_left = b * -100 + (1 - b) * 10;
  const double open_right = b * 10 + (1 - b) * -100;
  const double hl = TigerFilter::prob_heard_left(p, b);
  const double listen = -1 + kGamma * (hl * expectimax(p, TigerFilter::listen_update(p, b, true), k - 1) +
                                       (1 - hl) * expectimax(p, TigerFilter::listen_update(p, b, false), k - 1));
  return std::max({open_left, open_right, listen});
}

TigerParams params(double acc, int T, double stay) {
  TigerParams p;
  p.accuracy = acc;
  p.horizon = T;
  p.stay_prob = stay;
  return p;
}

}  // namespace

TEST(TigerFilter, MatchesBruteForceEnumeration) {
  Rng rng(11, "test", 0);
  for (const TigerParams& p : {params(0.8, 20, 1.0), params(0.7, 40, 0.9), params(0.85, 10, 0.6)}) {
    for (int trial = 0; trial < 40; ++trial) {
      TigerFilter f(p);
      f.reset();
      std::vector<bool> heard;
      const int len = 1 + static_cast<int>(rng.below(10));
      for (int t = 0; t < len; ++t) {
        const bool hl = rng.bernoulli(0.5);
        heard.push_back(hl);
        const float obs[2] = {hl ? 1.0F : 0.0F, hl ? 0.0F : 1.0F};
        f.update(Action{TigerParams::kListen}, obs, -1.0);
        ASSERT_NEAR(f.belief()(0), brute_force_posterior(p, heard), 1e-12);
      }
    }
  }
}

TEST(TigerAlphaSolver, PruneKeepsTheUpperEnvelope) {
  Rng rng(5, "test", 0);
  for (int trial = 0; trial < 50; ++trial) {
    std::vector<TigerAlphaSolver::Alpha> lines;
    for (int i = 0; i < 30; ++i) lines.push_back({rng.uniform(-10, 10), rng.uniform(-10, 10), i});
    const auto kept = TigerAlphaSolver::prune(lines);
    EXPECT_LT(kept.size(), lines.size());
    for (int g = 0; g <= 1000; ++g) {
      const double b = g / 1000.0;
      double all = -1e300, env = -1e300;
      for (const auto& l : lines) all = std::max(all, l.at(b));
      for (const auto& l : kept) env = std::max(env, l.at(b));
      ASSERT_NEAR(all, env, 1e-7);
    }
  }
}

TEST(TigerAlphaSolver, EqualsExpectimaxOnShortHorizons) {
  for (double stay : {1.0, 0.9}) {
    for (int T = 1; T <= 9; ++T) {
      const TigerParams p = params(0.75, T, stay);
      TigerAlphaSolver solver(p);
      solver.solve();
      for (double b : {0.5, 0.2, 0.93, 0.01}) ASSERT_NEAR(solver.value(b, T), expectimax(p, b, T), 1e-9) << T;
    }
  }
}

TEST(BayesSolvers, EverySolverAgreesWithItsMonteCarlo) {
  for (const auto& variant : task_variants()) {
    const std::string id = variant.id;
    const auto task = make_task(std::string(id));
    auto solvers = task->make_solvers();
    std::vector<double> values;
    for (auto& owned : solvers) {
      std::shared_ptr<BayesSolver> solver = std::move(owned);
      solver->solve();
      BayesPolicy policy(solver);
      const bool long_or_costly = task->spec().horizon > 100 || !task->spec().action.discrete;
      const EvalStats mc = evaluate(policy, *task, long_or_costly ? 10000 : 40000, 1000, 3, "eval", true);
      const double sem = mc.discounted_return.sem();
      EXPECT_NEAR(mc.discounted_return.mean(), solver->initial_value(), 3 * sem) << id << " " << solver->name();
      values.push_back(solver->initial_value());
    }
    // Two solvers solve slightly different problems (finite vs infinite horizon, Gittins).
    if (values.size() > 1) {
      EXPECT_NEAR(values[0], values[1], 0.1) << id;
    }
  }
}

TEST(BayesSolvers, BayesReturnClearsTheSolvedThreshold) {
  // method §1.8: each threshold sits a little below the Bayes-optimal episode return.
  for (const auto& v : task_variants()) {
    const auto task = make_task(v.id);
    auto solvers = task->make_solvers();
    std::shared_ptr<BayesSolver> solver = std::move(solvers.front());
    solver->solve();
    BayesPolicy policy(solver);
    const bool long_or_costly = task->spec().horizon > 100 || !task->spec().action.discrete;
    const EvalStats mc = evaluate(policy, *task, long_or_costly ? 10000 : 50000, 1000, 1, "eval", true);
    ASSERT_TRUE(v.solved_return.has_value());
    EXPECT_GT(mc.episode_return.mean(), *v.solved_return) << v.id;
  }
}

TEST(TigerSolvers, KnownValues) {
  // Stationary tiger_s08: the reference solver opens after enough net evidence; its value
  // at the uniform belief is positive and the policy listens first.
  TigerAlphaSolver s(params(0.8, 20, 1.0));
  s.solve();
  EXPECT_GT(s.value(0.5, 20), 2.0);
  EXPECT_LT(s.value(0.5, 20), 2.5);
  EXPECT_EQ(s.act(Eigen::VectorXd::Constant(1, 0.5), 20), TigerParams::kListen);
  EXPECT_EQ(s.act(Eigen::VectorXd::Constant(1, 0.999), 20), TigerParams::kOpenRight);
  EXPECT_EQ(s.act(Eigen::VectorXd::Constant(1, 0.001), 20), TigerParams::kOpenLeft);
  // One step to go: listening earns -1, opening at 0.5 earns -45.
  EXPECT_DOUBLE_EQ(s.value(0.5, 1), -1.0);
}

}  // namespace metarl
