// The template task (envs/coin, docs/adding-a-task.md): its filter against brute-force
// enumeration, and what "no Bayes solver" means for the references. The conformance suite
// (tests/conformance) runs it like every other registered task.
#include <gtest/gtest.h>

#include <cmath>

#include "analysis/report/compare.h"
#include "core/error.h"
#include "envs/coin/coin.h"
#include "envs/common/evaluate.h"
#include "envs/common/registry.h"

namespace metarl {
namespace {

// P(theta = high | flips), by enumerating both coins and every flip sequence consistent with
// the counts (the order does not matter, so each sequence weighs the same).
double brute_force_p_high(const CoinParams& p, const std::vector<bool>& heads) {
  double w_high = 0.5, w_low = 0.5;
  for (bool h : heads) {
    w_high *= h ? p.high : 1 - p.high;
    w_low *= h ? p.low : 1 - p.low;
  }
  return w_high / (w_high + w_low);
}

TEST(Coin, FilterEqualsEnumeration) {
  const CoinParams params{0.3, 0.9, 12};
  const auto task = make_task("coin(low=0.3,high=0.9,horizon=12)");
  auto env = task->make_env();
  auto filter = task->make_filter();
  Rng rng(3, "coin_test", 0);
  std::vector<float> obs(2);
  for (int episode = 0; episode < 20; ++episode) {
    env->reset(rng, obs.data());
    filter->reset();
    std::vector<bool> heads;
    for (int t = 0; t < 12; ++t) {
      const Action a{static_cast<int>(rng.below(2)), nullptr};
      const StepResult r = env->step(a, rng, obs.data());
      heads.push_back(obs[0] > 0.5F);
      EXPECT_EQ(r.reward, (a.index == 0) == heads.back() ? 1.0 : 0.0);
      filter->update(a, obs.data(), r.reward);
      EXPECT_NEAR(filter->belief()(0), brute_force_p_high(params, heads), 1e-12);
      const double p_heads = filter->belief()(0) * 0.9 + (1 - filter->belief()(0)) * 0.3;
      EXPECT_NEAR(filter->expected_rewards()(0), p_heads, 1e-12);
      EXPECT_EQ(r.terminated, t == 11);
    }
  }
}

TEST(Coin, WithoutASolverTheReferencesAreTheRandomPolicyAlone) {
  const auto task = make_task("coin");
  EXPECT_TRUE(task->make_solvers().empty());
  const References refs = compute_references(*task, 2000, 1, 100);
  EXPECT_FALSE(refs.has_bayes);
  EXPECT_NEAR(refs.random.episode_return.mean(), 10.0, 4 * refs.random.episode_return.sem());  // half of 20 calls
  RandomPolicy agent(2);
  const EvalStats sampled = evaluate(agent, *task, 2000, 100, 1, "eval", false);
  const nlohmann::json cmp = compare_with_references(sampled, &sampled, refs, std::nullopt);
  for (const char* key : {"bayes_return", "bayes_value", "normalized_score", "gap_to_bayes", "greedy_gap_to_bayes"})
    EXPECT_TRUE(cmp.at(key).is_null()) << key;
  EXPECT_EQ(cmp.at("bayes_skipped"), "the task has no Bayes-optimal solver");
  EXPECT_TRUE(cmp.at("random_return").is_number());
}

TEST(Coin, BadParametersAreErrors) {
  EXPECT_THROW(make_task("coin(low=0.8,high=0.2)"), Error);
  EXPECT_THROW(make_task("coin(low=1.5)"), Error);
}

}  // namespace
}  // namespace metarl
