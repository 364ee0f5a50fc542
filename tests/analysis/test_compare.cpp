#include <gtest/gtest.h>

#include <cmath>

#include "analysis/report/compare.h"
#include "envs/common/evaluate.h"
#include "envs/common/registry.h"

namespace metarl {
namespace {

EvalStats stats_of(const std::vector<double>& returns) {
  EvalStats s;
  for (double r : returns) {
    s.episode_return.add(r);
    s.discounted_return.add(r);
    s.episode_length.add(1);
    s.returns.push_back(r);
  }
  return s;
}

}  // namespace

TEST(Compare, PairedGapCancelsWhatBothPoliciesShare) {
  // The agent earns exactly 0.25 less than Bayes on every episode: the gap is known exactly,
  // whatever the spread of the returns themselves.
  const std::vector<double> bayes = {3, -7, 12, 0.5, 9, -2};
  std::vector<double> agent;
  for (double r : bayes) agent.push_back(r - 0.25);
  const Gap g = gap_to(stats_of(bayes), stats_of(agent));
  EXPECT_TRUE(g.paired);
  EXPECT_NEAR(g.mean, 0.25, 1e-12);
  EXPECT_NEAR(g.sem, 0.0, 1e-12);

  // By hand: differences (1, 3) have mean 2 and sd sqrt(2), so sem 1.
  const Gap h = gap_to(stats_of({4, 6}), stats_of({3, 3}));
  EXPECT_NEAR(h.mean, 2.0, 1e-12);
  EXPECT_NEAR(h.sem, 1.0, 1e-12);

  // Different episode counts cannot be paired: the two standard errors combine.
  const EvalStats a = stats_of({1, 2, 3}), b = stats_of({1, 5});
  const Gap u = gap_to(b, a);
  EXPECT_FALSE(u.paired);
  EXPECT_NEAR(u.mean, 3.0 - 2.0, 1e-12);
  EXPECT_NEAR(u.sem, std::hypot(a.episode_return.sem(), b.episode_return.sem()), 1e-12);
}

TEST(Compare, ControlVariateReturnIsTheExactBayesReturnMinusThePairedGap) {
  References refs;
  refs.solver = "test";
  refs.bayes = stats_of({10, 20, 30, 40});
  refs.random = stats_of({0, 0, 1, 1});
  refs.bayes_expected_return = 26.0;  // the Monte Carlo above is 25 by chance
  const EvalStats agent = stats_of({9, 19, 29, 39});
  const nlohmann::json out = compare_with_references(agent, &agent, refs, 24.0);
  EXPECT_TRUE(out["gap_to_bayes_paired"].get<bool>());
  EXPECT_NEAR(out["gap_to_bayes"].get<double>(), 1.0, 1e-12);
  EXPECT_NEAR(out["return_cv_mean"].get<double>(), 25.0, 1e-12);
  EXPECT_NEAR(out["return_cv_sem"].get<double>(), 0.0, 1e-12);
  EXPECT_NEAR(out["greedy_gap_to_bayes"].get<double>(), 1.0, 1e-12);
  EXPECT_TRUE(out["solved"].get<bool>());  // the verdict stays method §1.8's: the sampled mean, 24 >= 24

  refs.bayes_expected_return.reset();
  const nlohmann::json plain = compare_with_references(agent, nullptr, refs, 24.0);
  EXPECT_FALSE(plain.contains("return_cv_mean"));
  EXPECT_TRUE(plain["bayes_expected_return"].is_null());
}

TEST(Compare, PoliciesOnTheSameBanditStreamShareTheirLuck) {
  // The bandit draws the arms at reset and one uniform per pull, whichever arm is pulled, so
  // two policies on the same stream face the same arms and the same coins: the paired gap's
  // error is a fraction of the unpaired one. The greedy posterior-mean policy trails Bayes.
  auto task = make_task(nlohmann::json("bandit"));
  auto solvers = task->make_solvers();
  std::shared_ptr<BayesSolver> dp = std::move(solvers.front());
  dp->solve();
  BayesPolicy bayes(dp);
  GreedyPosteriorPolicy greedy(*task);
  const EvalStats b = evaluate(bayes, *task, 20000, 500, 11, "eval", true);
  const EvalStats g = evaluate(greedy, *task, 20000, 500, 11, "eval", true);
  const Gap paired = gap_to(b, g);
  ASSERT_TRUE(paired.paired);
  const double unpaired_sem = std::hypot(b.episode_return.sem(), g.episode_return.sem());
  EXPECT_LT(paired.sem, 0.5 * unpaired_sem);
  EXPECT_GT(paired.mean, 3 * paired.sem);  // Bayes is better, and the paired gap shows it

  // A different stream shares nothing: the paired error is then about the unpaired one.
  const EvalStats other = evaluate(greedy, *task, 20000, 500, 12, "eval", true);
  EXPECT_GT(gap_to(b, other).sem, 0.8 * unpaired_sem);
}

}  // namespace metarl
