#include <gtest/gtest.h>

#include <cmath>
#include <functional>

#include "core/error.h"
#include "envs/bandit/bandit.h"
#include "envs/cart/cart.h"
#include "envs/common/evaluate.h"
#include "envs/common/registry.h"
#include "envs/dynbandit/dynbandit.h"
#include "envs/oracle/oracle.h"

namespace metarl {
namespace {
constexpr double kGamma = 0.95;

// Predictive probability of a success from Beta integrals: B(s + 2, f + 1) / B(s + 1, f + 1).
double predictive(int s, int f) {
  auto lbeta = [](double a, double b) { return std::lgamma(a) + std::lgamma(b) - std::lgamma(a + b); };
  return std::exp(lbeta(s + 2, f + 1) - lbeta(s + 1, f + 1));
}

// Expectimax over the whole history tree, no memo: the definition of the optimum.
double bandit_expectimax(int s1, int f1, int s2, int f2, int steps) {
  if (steps == 0) return 0.0;
  const double p1 = predictive(s1, f1), p2 = predictive(s2, f2);
  const double q1 = p1 * (1 + kGamma * bandit_expectimax(s1 + 1, f1, s2, f2, steps - 1)) +
                    (1 - p1) * kGamma * bandit_expectimax(s1, f1 + 1, s2, f2, steps - 1);
  const double q2 = p2 * (1 + kGamma * bandit_expectimax(s1, f1, s2 + 1, f2, steps - 1)) +
                    (1 - p2) * kGamma * bandit_expectimax(s1, f1, s2, f2 + 1, steps - 1);
  return std::max(q1, q2);
}
}  // namespace

TEST(Bandit, PosteriorMeanMatchesNumericalIntegration) {
  BanditFilter f;
  f.reset();
  const int pulls[][2] = {{0, 1}, {0, 0}, {1, 1}, {0, 1}, {1, 0}, {0, 1}};  // (arm, reward)
  for (const auto& pr : pulls) f.update(Action{pr[0]}, nullptr, pr[1]);
  const Eigen::VectorXd b = f.belief();
  EXPECT_EQ(b(0), 4);  // arm 1: 4 pulls, 3 rewarded
  EXPECT_EQ(b(1), 3);
  for (int arm = 0; arm < 2; ++arm) {
    const int s = static_cast<int>(b(2 * arm + 1)), fl = static_cast<int>(b(2 * arm) - b(2 * arm + 1));
    double num = 0, den = 0;
    for (int i = 0; i < 100000; ++i) {
      const double th = (i + 0.5) / 100000;
      const double w = std::pow(th, s) * std::pow(1 - th, fl);
      num += th * w;
      den += w;
    }
    EXPECT_NEAR(bandit_posterior_mean(b, arm), num / den, 1e-6);
  }
}

TEST(Bandit, DPEqualsExpectimaxOnShortHorizons) {
  for (int T = 1; T <= 7; ++T) {
    BanditDPSolver dp(BanditParams{T});
    dp.solve();
    EXPECT_NEAR(dp.initial_value(), bandit_expectimax(0, 0, 0, 0, T), 1e-10) << T;
  }
}

namespace {
// Undiscounted return of `dp`'s policy over the whole history tree: the action comes from the
// solver's public act() on a filter fed the history, the outcome from the Beta integrals.
double policy_return_by_tree(const BanditDPSolver& dp, const BanditFilter& filter, int steps) {
  if (steps == 0) return 0.0;
  const Eigen::VectorXd counts = filter.belief();  // (pulls 1, successes 1, pulls 2, successes 2)
  const int arm = dp.act(counts, steps);
  const int s = static_cast<int>(counts(2 * arm + 1)), f = static_cast<int>(counts(2 * arm)) - s;
  const double p = predictive(s, f);
  BanditFilter win = filter, lose = filter;
  win.update(Action{arm}, nullptr, 1.0);
  lose.update(Action{arm}, nullptr, 0.0);
  return p * (1.0 + policy_return_by_tree(dp, win, steps - 1)) + (1 - p) * policy_return_by_tree(dp, lose, steps - 1);
}
}  // namespace

TEST(Bandit, ExpectedEpisodeReturnOfThePolicyIsExact) {
  // T = 2 by hand: the first pull (a tie, arm 1) succeeds with 1/2; then arm 1 is kept
  // (mean 2/3) after a success and arm 2 (mean 1/2) taken after a failure: 1/2 + 1/3 + 1/4.
  BanditDPSolver two(BanditParams{2});
  EXPECT_FALSE(two.expected_episode_return().has_value());  // not solved yet
  two.solve();
  EXPECT_NEAR(*two.expected_episode_return(), 13.0 / 12.0, 1e-12);
  for (int T = 1; T <= 8; ++T) {
    BanditDPSolver dp(BanditParams{T});
    dp.solve();
    BanditFilter root;
    root.reset();
    EXPECT_NEAR(*dp.expected_episode_return(), policy_return_by_tree(dp, root, T), 1e-10) << T;
  }
  // T = 40, the `bandit` variant: Monte Carlo of the same policy agrees within 3 sem, and the
  // exact return sits above the solved threshold (method §1.8 asks for that).
  auto task = make_task(nlohmann::json("bandit"));
  auto solvers = task->make_solvers();
  std::shared_ptr<BayesSolver> dp = std::move(solvers.front());
  dp->solve();
  BayesPolicy bayes(dp);
  const EvalStats mc = evaluate(bayes, *task, 40000, 1000, 7, "eval", true);
  const double exact = *dp->expected_episode_return();
  EXPECT_NEAR(mc.episode_return.mean(), exact, 3 * mc.episode_return.sem());
  EXPECT_GT(exact, *find_variant(*task)->solved_return);
}

// Sizes inside the documented ranges can be past the machine: the estimate refuses them
// before a byte is allocated (bandit(horizon=200): (T+1)^4 entries, about 24 GiB).
TEST(Bandit, ASolvePastTheMemoryLimitIsRefusedBeforeItStarts) {
  ::setenv("METARL_MEMORY_LIMIT", "4G", 1);
  BanditParams p;
  p.horizon = 200;
  BanditDPSolver dp(p);
  EXPECT_NEAR(dp.estimate().bytes, 16 * std::pow(201.0, 4), 1);
  try {
    solve_within_limits(dp, "bandit(horizon=200)");
    ADD_FAILURE() << "a 24 GiB solve started";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("the finite_horizon_dp solve of bandit(horizon=200) needs about 24.3 GiB"),
              std::string::npos)
        << e.what();
  }
  ::unsetenv("METARL_MEMORY_LIMIT");
  p.horizon = 10;
  BanditDPSolver small(p);
  EXPECT_NO_THROW(solve_within_limits(small, "bandit(horizon=10)"));
}

TEST(Bandit, GittinsIndexMatchesPublishedTable) {
  // Gittins' table: Beta(1, 1) at discount 0.9 has index 0.7029.
  EXPECT_NEAR(gittins_index(1, 1, 0.9, 400), 0.7029, 1e-4);
  // Stable under deeper truncation.
  for (double a : {1.0, 3.0}) {
    for (double b : {1.0, 5.0}) {
      EXPECT_NEAR(gittins_index(a, b, 0.95, 300), gittins_index(a, b, 0.95, 600), 1e-5);
    }
  }
  // The index exceeds the posterior mean (the value of information) and rises with successes.
  EXPECT_GT(gittins_index(1, 1, 0.95, 300), 0.5);
  EXPECT_GT(gittins_index(2, 1, 0.95, 300), gittins_index(1, 1, 0.95, 300));
}

TEST(Bandit, GittinsPolicyIsNearlyOptimalButNotBetter) {
  BanditDPSolver dp(BanditParams{40});
  BanditGittinsSolver gittins(BanditParams{40});
  dp.solve();
  gittins.solve();
  EXPECT_LE(gittins.initial_value(), dp.initial_value() + 1e-9);
  EXPECT_GT(gittins.initial_value(), dp.initial_value() - 0.05);
}

namespace {
// P(s_{1,t} = 0, s_{2,t} = 0 marginals | rewards) by enumerating both arms' hidden paths.
Eigen::Vector2d dynbandit_brute_force(const DynBanditParams& p, const std::vector<std::pair<int, int>>& pulls) {
  const int k = static_cast<int>(pulls.size());
  Eigen::Vector2d zero = Eigen::Vector2d::Zero();
  double total = 0;
  const uint32_t paths = 1U << (2 * (k + 1));
  for (uint32_t path = 0; path < paths; ++path) {
    auto state = [&](int arm, int t) { return static_cast<int>((path >> (2 * t + arm)) & 1U); };
    double w = 0.25;
    for (int t = 0; t <= k; ++t) {
      if (t > 0)
        for (int arm = 0; arm < 2; ++arm) w *= state(arm, t) == state(arm, t - 1) ? p.stay[arm] : 1 - p.stay[arm];
      if (t < k) {
        const int arm = pulls[t].first;
        const double pr = p.p[arm][state(arm, t)];
        w *= pulls[t].second ? pr : 1 - pr;
      }
    }
    total += w;
    for (int arm = 0; arm < 2; ++arm)
      if (state(arm, k) == 0) zero(arm) += w;
  }
  return zero / total;
}
}  // namespace

TEST(DynBandit, FilterMatchesBruteForceEnumeration) {
  DynBanditParams asym;
  asym.p[1][0] = 0.4;
  asym.p[1][1] = 0.6;
  asym.stay[1] = 0.5;
  Rng rng(2, "test", 0);
  for (const DynBanditParams& p : {DynBanditParams{}, asym}) {
    for (int trial = 0; trial < 20; ++trial) {
      DynBanditFilter f(p);
      f.reset();
      std::vector<std::pair<int, int>> pulls;
      for (int t = 0; t < 6; ++t) {
        pulls.emplace_back(static_cast<int>(rng.below(2)), rng.bernoulli(0.5) ? 1 : 0);
        f.update(Action{pulls.back().first}, nullptr, pulls.back().second);
        const Eigen::Vector2d bf = dynbandit_brute_force(p, pulls);
        ASSERT_NEAR(f.belief()(0), bf(0), 1e-12);
        ASSERT_NEAR(f.belief()(1), bf(1), 1e-12);
      }
    }
  }
}

TEST(DynBandit, ValueConvergesUnderGridRefinement) {
  for (const char* id : {"dynbandit_sym", "dynbandit_asym_reward", "dynbandit_asym_transition"}) {
    const auto task = make_task(id);
    auto solvers = task->make_solvers();
    auto* coarse = dynamic_cast<DynBanditGridSolver*>(solvers.front().get());
    ASSERT_NE(coarse, nullptr);
    coarse->solve();
    DynBanditParams p;
    const auto j = task->to_json();
    p.p[0][0] = j["p1_s0"];
    p.p[0][1] = j["p1_s1"];
    p.p[1][0] = j["p2_s0"];
    p.p[1][1] = j["p2_s1"];
    p.stay[0] = j["stay1"];
    p.stay[1] = j["stay2"];
    DynBanditGridSolver fine(p, 2 * 101 - 1);  // twice as fine: half the spacing
    fine.solve();
    EXPECT_NEAR(coarse->initial_value(), fine.initial_value(), 1e-3 * std::abs(fine.initial_value())) << id;
  }
}

TEST(Oracle, ExhaustiveSearchFindsOracleFirst) {
  for (const std::vector<int>& targets : {std::vector<int>{1, 2, 3, 4, 5, 6, 7, 8, 9, 10},
                                          std::vector<int>{1, 2, 3, 4, 5}, std::vector<int>{6, 7, 8, 9, 10}}) {
    OracleParams p;
    p.targets = targets;
    OracleSolver solver(p);
    solver.solve();
    OracleFilter f(p);
    f.reset();
    EXPECT_EQ(solver.act(f.belief(), 6), OracleParams::kOracle);
    const int k = targets[targets.size() / 2];
    f.update(Action{OracleParams::kOracle}, nullptr, 0.1 * k);
    EXPECT_NEAR(f.belief()(k - 1), 1.0, 1e-12);
    for (int stg = 5; stg >= 1; --stg) EXPECT_EQ(solver.act(f.belief(), stg), k - 1);
    // Oracle first, then the target every remaining step.
    double mean_k = 0;
    for (int t : targets) mean_k += t;
    mean_k /= static_cast<double>(targets.size());
    double expected = 0.1 * mean_k;
    for (int t = 1; t < 6; ++t) expected += std::pow(kGamma, t) * 5.0;
    EXPECT_NEAR(solver.initial_value(), expected, 1e-12);
  }
}

TEST(Oracle, FilterKeepsConsistentTargets) {
  OracleParams p;
  OracleFilter f(p);
  f.reset();
  f.update(Action{2}, nullptr, 1.0);  // arm 3 is not the target
  EXPECT_EQ(f.belief()(2), 0.0);
  EXPECT_NEAR(f.belief()(0), 1.0 / 9, 1e-12);
  f.update(Action{4}, nullptr, 5.0);  // arm 5 is
  EXPECT_NEAR(f.belief()(4), 1.0, 1e-12);
}

}  // namespace metarl

namespace metarl {

TEST(Cart, GaussHermiteIntegratesPolynomialsExactly) {
  std::vector<double> x, w;
  gauss_hermite(10, x, w);
  auto moment = [&](int k) {
    double s = 0;
    for (size_t i = 0; i < x.size(); ++i) s += w[i] * std::pow(x[i], k);
    return s;
  };
  EXPECT_NEAR(moment(0), 1.0, 1e-12);
  EXPECT_NEAR(moment(1), 0.0, 1e-12);
  EXPECT_NEAR(moment(2), 1.0, 1e-12);
  EXPECT_NEAR(moment(4), 3.0, 1e-10);
  EXPECT_NEAR(moment(6), 15.0, 1e-9);
}

TEST(Cart, FilterMatchesImportanceWeightedMonteCarlo) {
  // Simulate trajectories, then estimate P(g = +1 | actions, positions, rewards) by drawing g
  // from the prior and weighting each draw by the Gaussian likelihood of the rewards.
  const auto task = make_task("cart");
  CartParams p;
  Rng rng(9, "test", 0), is_rng(9, "importance", 0);
  for (int trial = 0; trial < 10; ++trial) {
    auto env = task->make_env();
    float obs[1];
    env->reset(rng, obs);
    CartFilter f(p);
    f.reset();
    f.observe_initial(obs);
    std::vector<double> as, xs, rs;
    for (int t = 0; t < 6; ++t) {
      const float a = static_cast<float>(rng.uniform(-1, 1));
      const double r = env->step(Action{0, &a}, rng, obs).reward;
      f.update(Action{0, &a}, obs, r);
      as.push_back(a);
      xs.push_back(obs[0]);
      rs.push_back(r);
    }
    double w_plus = 0, w_all = 0;
    for (int k = 0; k < 20000; ++k) {
      const double g = is_rng.bernoulli(0.5) ? 1.0 : -1.0;
      double log_w = 0;
      for (size_t t = 0; t < as.size(); ++t) {
        const double d = rs[t] - CartParams::mean_reward(xs[t], as[t], g);
        log_w += -0.5 * d * d / (p.noise * p.noise);
      }
      // Relative weights: subtract a fixed offset so exp() does not underflow.
      const double w = std::exp(log_w + 50.0);
      w_all += w;
      if (g > 0) w_plus += w;
    }
    const double is_estimate = w_all > 0 ? w_plus / w_all : 0.5;
    EXPECT_NEAR(f.belief()(0), is_estimate, 0.02) << trial;
    EXPECT_FLOAT_EQ(static_cast<float>(f.belief()(1)), obs[0]);
  }
}

TEST(Cart, ValueConvergesUnderGridRefinement) {
  CartParams p;
  CartGridSolver coarse(p);
  coarse.solve();
  CartGridSolver::Grid fine_grid;
  fine_grid.beliefs = 2 * fine_grid.beliefs - 1;
  fine_grid.positions = 2 * fine_grid.positions - 1;
  fine_grid.actions = 2 * fine_grid.actions - 1;
  CartGridSolver fine(p, fine_grid);
  fine.solve();
  EXPECT_NEAR(coarse.initial_value(), fine.initial_value(), 2e-3 * std::abs(fine.initial_value()));
}

}  // namespace metarl

namespace metarl {
namespace {

// The analysis's projection onto valid beliefs (method §4.5), by hand.
TEST(ProjectBelief, EachSegmentKindByHand) {
  using K = BeliefSegment::Kind;
  const Eigen::Vector2d ref2(0.5, 0.5);
  EXPECT_EQ(project_belief({{K::Probability, 0, 2}}, Eigen::Vector2d(-0.2, 1.3), ref2), Eigen::Vector2d(0, 1));
  EXPECT_TRUE(project_belief({{K::Simplex, 0, 2}}, Eigen::Vector2d(-0.2, 0.6), ref2).isApprox(Eigen::Vector2d(0, 1)));
  EXPECT_TRUE(
      project_belief({{K::Simplex, 0, 2}}, Eigen::Vector2d(0.3, 0.9), ref2).isApprox(Eigen::Vector2d(0.25, 0.75)));
  // Near-uniform on arms 1 and 3 of 4 (plus noise): uniform on exactly those.
  EXPECT_TRUE(
      project_belief({{K::UniformSubset, 0, 4}}, Eigen::Vector4d(0.49, 0.02, 0.52, -0.01), Eigen::Vector4d(1, 0, 0, 0))
          .isApprox(Eigen::Vector4d(0.5, 0, 0.5, 0)));
  // Pulls and successes: the reference has 5 pulls in all; successes never exceed pulls.
  const Eigen::Vector4d counts_ref(2, 1, 3, 3);
  EXPECT_EQ(project_belief({{K::BanditCounts, 0, 4}}, Eigen::Vector4d(1.6, 2.4, 2.2, -0.3), counts_ref),
            Eigen::Vector4d(2, 2, 3, 0));
  EXPECT_EQ(project_belief({{K::BanditCounts, 0, 4}}, Eigen::Vector4d(7.0, 1.0, 0.0, 0.0), counts_ref),
            Eigen::Vector4d(5, 1, 0, 0));
  EXPECT_EQ(project_belief({{K::Probability, 0, 1}, {K::Observed, 1, 1}}, Eigen::Vector2d(0.4, 9.0), ref2),
            Eigen::Vector2d(0.4, 0.5));
  EXPECT_THROW(project_belief({{K::Probability, 0, 3}}, Eigen::Vector2d(0, 0), ref2), Error);
}

}  // namespace
}  // namespace metarl
