// The suite every registered task must pass: random rollouts within the spec's bounds,
// reproducible trajectories, and expected rewards that agree with sampled rewards.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <sstream>

#include "core/error.h"
#include "core/stats.h"
#include "envs/common/belief.h"
#include "envs/common/registry.h"

namespace metarl {
namespace {

std::vector<std::string> all_tasks() {
  std::vector<std::string> out;
  for (const auto& v : task_variants()) out.push_back(v.id);
  for (const auto& f : task_families()) {  // each family at its defaults, if it has them
    const bool required =
        std::any_of(f.params.begin(), f.params.end(), [](const auto& p) { return p.default_value.is_null(); });
    if (!required && std::find(out.begin(), out.end(), f.name) == out.end()) out.push_back(f.name);
  }
  // Tasks from .POMDP files: the test Tiger and the classic problems of data/pomdp.
  const std::string source = METARL_SOURCE_DIR;
  out.push_back("pomdp(file=" + source + "/tests/data/pomdp/tiger.POMDP,horizon=25)");
  for (const char* f : {"tiger.95", "1d", "parr95.95", "4x3.95", "cheese.95", "shuttle.95"}) {
    out.push_back("pomdp(file=" + source + "/data/pomdp/" + f + ".POMDP,horizon=30)");
  }
  return out;
}

// Every family (but .POMDP files, which the list above covers) with one parameter at a finite
// bound the schema accepts, the others at their defaults: a number at an inclusive bound, an
// integer at its least value (its largest, a horizon's, would only be slow). Such values are
// where a filter divides by a zero likelihood.
std::vector<std::string> boundary_tasks() {
  std::vector<std::string> out;
  for (const auto& f : task_families()) {
    if (f.name == "pomdp") continue;
    for (const auto& p : f.params) {
      std::vector<double> bounds;
      if (p.type == TaskParam::Type::Number) {
        if (std::isfinite(p.min) && !p.min_exclusive) bounds.push_back(p.min);
        if (std::isfinite(p.max) && !p.max_exclusive) bounds.push_back(p.max);
      } else if (p.type == TaskParam::Type::Int && std::isfinite(p.min)) {
        bounds.push_back(p.min);
      }
      for (double b : bounds) {
        if (p.default_value.is_number() && p.default_value.get<double>() == b) continue;
        std::ostringstream value;
        value << b;
        const std::string task = f.name + "(" + p.name + "=" + value.str() + ")";
        try {
          make_task(task);
        } catch (const Error&) {
          continue;  // refused with a message (another parameter's constraint): the registry's tests
        }
        out.push_back(task);
      }
    }
  }
  return out;
}

// A random action of the task's space: an index, or values uniform in the box.
struct RandomAction {
  std::vector<float> values;
  Action draw(const ActionSpace& space, Rng& rng) {
    if (space.discrete) return Action{static_cast<int>(rng.below(space.n)), nullptr};
    values.resize(space.dim());
    for (int d = 0; d < space.dim(); ++d) values[d] = static_cast<float>(rng.uniform(space.low[d], space.high[d]));
    return Action{0, values.data()};
  }
};

struct Trajectory {
  std::vector<float> obs;
  std::vector<double> rewards;
  std::vector<float> actions;
  bool operator==(const Trajectory& o) const { return obs == o.obs && rewards == o.rewards && actions == o.actions; }
};

Trajectory rollout(const Task& task, uint64_t seed, int episodes) {
  const TaskSpec& spec = task.spec();
  auto env = task.make_env();
  Rng env_rng(seed, "conformance", 0), act_rng(seed, "conformance_actions", 0);
  Trajectory tr;
  RandomAction random;
  std::vector<float> obs(std::max(spec.obs_dim, 1));
  for (int e = 0; e < episodes; ++e) {
    env->reset(env_rng, obs.data());
    tr.obs.insert(tr.obs.end(), obs.begin(), obs.begin() + spec.obs_dim);
    for (int t = 0;; ++t) {
      const Action a = random.draw(spec.action, act_rng);
      const StepResult r = env->step(a, env_rng, obs.data());
      tr.actions.push_back(spec.action.discrete ? static_cast<float>(a.index) : a.values[0]);
      tr.rewards.push_back(r.reward);
      tr.obs.insert(tr.obs.end(), obs.begin(), obs.begin() + spec.obs_dim);
      EXPECT_EQ(env->t(), t + 1);
      // The horizon ends the episode as the task's own end does (method §3.4): never a truncation.
      EXPECT_FALSE(r.truncated);
      if (t + 1 == spec.horizon) {
        EXPECT_TRUE(r.terminated);
      }
      if (r.terminated || r.truncated) break;
      EXPECT_LT(t + 1, spec.horizon);
    }
  }
  return tr;
}

class Conformance : public ::testing::TestWithParam<std::string> {};

}  // namespace

TEST_P(Conformance, SpecIsConsistent) {
  const auto task = make_task(GetParam());
  const TaskSpec& spec = task->spec();
  EXPECT_GE(spec.horizon, 1);
  EXPECT_GE(spec.obs_dim, 0);
  EXPECT_LE(spec.reward_min, spec.reward_max);
  EXPECT_LE(spec.obs_low, spec.obs_high);
  EXPECT_GT(spec.discount, 0.0);
  EXPECT_LE(spec.discount, 1.0);
  if (spec.action.discrete) {
    EXPECT_GE(spec.action.n, 1);
    EXPECT_EQ(static_cast<int>(spec.action_names.size()), spec.action.n);
  } else {
    ASSERT_EQ(spec.action.low.size(), spec.action.high.size());
    ASSERT_GE(spec.action.dim(), 1);
    for (int d = 0; d < spec.action.dim(); ++d) EXPECT_LT(spec.action.low[d], spec.action.high[d]);
    EXPECT_EQ(static_cast<int>(spec.action_names.size()), spec.action.dim());
  }
  EXPECT_EQ(make_task(spec.id)->spec().id, spec.id);  // the canonical id builds the same task
  // A solver is optional (docs/adding-a-task.md), but every task of the paper's tables has one.
  const TaskVariant* variant = find_variant(*task);
  if (variant && variant->solved_return) {
    EXPECT_FALSE(task->make_solvers().empty());
  }
}

TEST_P(Conformance, RandomRolloutsStayWithinBounds) {
  const auto task = make_task(GetParam());
  const TaskSpec& spec = task->spec();
  const Trajectory tr = rollout(*task, 1, 300);
  for (float o : tr.obs) {
    EXPECT_GE(o, spec.obs_low);
    EXPECT_LE(o, spec.obs_high);
  }
  for (double r : tr.rewards) {
    EXPECT_GE(r, spec.reward_min);
    EXPECT_LE(r, spec.reward_max);
  }
}

// The predictive agent's decoders rely on these declarations (method §3.3).
TEST_P(Conformance, OutcomesFitTheDeclaredLikelihoods) {
  const auto task = make_task(GetParam());
  const TaskSpec& spec = task->spec();
  EXPECT_NE(spec.reward_likelihood, Likelihood::None);
  if (spec.reward_likelihood == Likelihood::Bernoulli) {
    EXPECT_EQ(spec.reward_values.size(), 2U);
  }
  if (spec.reward_likelihood == Likelihood::Categorical) {
    EXPECT_GE(spec.reward_values.size(), 2U);
    EXPECT_TRUE(std::is_sorted(spec.reward_values.begin(), spec.reward_values.end()));
  }
  EXPECT_EQ(spec.obs_likelihood == Likelihood::None, spec.obs_dim == 0);
  EXPECT_NE(spec.obs_likelihood, Likelihood::Bernoulli);
  const Trajectory tr = rollout(*task, 3, 300);
  if (spec.reward_likelihood == Likelihood::Bernoulli || spec.reward_likelihood == Likelihood::Categorical) {
    for (double r : tr.rewards) EXPECT_GE(spec.reward_class(r), 0) << "reward " << r;
  }
  if (spec.obs_likelihood == Likelihood::Categorical) {
    for (size_t k = 0; k + spec.obs_dim <= tr.obs.size(); k += spec.obs_dim)
      EXPECT_GE(spec.obs_class(tr.obs.data() + k), 0) << "observation at " << k;
  }
}

TEST_P(Conformance, SameSeedSameTrajectoryOtherSeedOther) {
  const auto task = make_task(GetParam());
  EXPECT_TRUE(rollout(*task, 7, 50) == rollout(*task, 7, 50));
  EXPECT_FALSE(rollout(*task, 7, 50) == rollout(*task, 8, 50));
}

TEST_P(Conformance, ExpectedRewardsMatchSampledRewards) {
  const auto task = make_task(GetParam());
  const TaskSpec& spec = task->spec();
  auto env = task->make_env();
  Rng rng(3, "conformance", 0), act_rng(3, "conformance_actions", 0);
  RandomAction random;
  std::vector<float> obs(std::max(spec.obs_dim, 1));
  for (int state = 0; state < 10; ++state) {
    env->reset(rng, obs.data());
    // Walk a few random non-terminal steps to reach varied states.
    const int walk = static_cast<int>(act_rng.below(std::min(spec.horizon, 5)));
    for (int k = 0; k < walk && env->t() + 1 < spec.horizon; ++k) {
      auto probe = env->clone();
      const Action a = random.draw(spec.action, act_rng);
      if (probe->step(a, rng, obs.data()).terminated) continue;
      env->step(a, rng, obs.data());
    }
    if (spec.action.discrete) {
      ASSERT_EQ(env->expected_rewards().size(), spec.action.n);
    }
    const int probes = spec.action.discrete ? spec.action.n : 5;
    for (int p = 0; p < probes; ++p) {
      const Action a = spec.action.discrete ? Action{p, nullptr} : random.draw(spec.action, act_rng);
      const double expected = env->expected_reward(a);
      if (spec.action.discrete) {
        EXPECT_EQ(expected, env->expected_rewards()(p));
      }
      RunningStats s;
      for (int k = 0; k < 4000; ++k) {
        auto copy = env->clone();
        s.add(copy->step(a, rng, obs.data()).reward);
      }
      EXPECT_NEAR(s.mean(), expected, 4 * s.sem() + 1e-9) << "probe " << p;
    }
  }
}

// The analysis projects mapped states onto valid beliefs by the filter's layout (method §4.5):
// the layout must cover the belief exactly, every belief the filter produces must be left
// alone by the projection, and a perturbed belief must come back valid.
TEST_P(Conformance, BeliefLayoutCoversTheBeliefAndValidBeliefsAreFixedPoints) {
  const auto task = make_task(GetParam());
  const TaskSpec& spec = task->spec();
  auto filter = task->make_filter();  // every solver's too (TheTasksFilterIsTheOneItsSolversPlanOn)
  auto env = task->make_env();
  Rng rng(5, "conformance", 0), act_rng(5, "conformance_actions", 0), noise(5, "conformance_noise", 0);
  RandomAction random;
  std::vector<float> obs(std::max(spec.obs_dim, 1));
  for (int episode = 0; episode < 5; ++episode) {
    env->reset(rng, obs.data());
    filter->reset();
    filter->observe_initial(obs.data());
    for (int t = 0; t < spec.horizon; ++t) {
      const Eigen::VectorXd b = filter->belief();
      const BeliefLayout layout = filter->layout();
      int next = 0;
      for (const BeliefSegment& seg : layout) {
        ASSERT_EQ(seg.begin, next) << "segments must tile the belief in order";
        ASSERT_GT(seg.size, 0);
        next += seg.size;
      }
      ASSERT_EQ(next, b.size());
      ASSERT_LT((project_belief(layout, b, b) - b).cwiseAbs().maxCoeff(), 1e-12) << "t " << t;
      Eigen::VectorXd perturbed = b;
      for (Eigen::Index i = 0; i < b.size(); ++i) perturbed(i) += 0.7 * noise.normal() * (1 + std::abs(b(i)));
      const Eigen::VectorXd q = project_belief(layout, perturbed, b);
      for (const BeliefSegment& seg : layout) {
        const auto v = q.segment(seg.begin, seg.size);
        switch (seg.kind) {
          case BeliefSegment::Kind::Probability:
            EXPECT_GE(v.minCoeff(), 0.0);
            EXPECT_LE(v.maxCoeff(), 1.0);
            break;
          case BeliefSegment::Kind::Simplex:
            EXPECT_GE(v.minCoeff(), 0.0);
            EXPECT_NEAR(v.sum(), 1.0, 1e-12);
            break;
          case BeliefSegment::Kind::UniformSubset: {
            EXPECT_NEAR(v.sum(), 1.0, 1e-12);
            const double top = v.maxCoeff();
            for (Eigen::Index i = 0; i < v.size(); ++i) EXPECT_TRUE(v(i) == 0.0 || std::abs(v(i) - top) < 1e-12);
            break;
          }
          case BeliefSegment::Kind::BanditCounts: {
            double pulls = 0, reference_pulls = 0;
            for (int a = 0; a < seg.size / 2; ++a) {
              EXPECT_EQ(v(2 * a), std::round(v(2 * a)));
              EXPECT_EQ(v(2 * a + 1), std::round(v(2 * a + 1)));
              EXPECT_GE(v(2 * a + 1), 0.0);
              EXPECT_LE(v(2 * a + 1), v(2 * a));
              pulls += v(2 * a);
              reference_pulls += b(seg.begin + 2 * a);
            }
            EXPECT_EQ(pulls, reference_pulls);
            break;
          }
          case BeliefSegment::Kind::Observed:
            EXPECT_EQ(v, b.segment(seg.begin, seg.size));
            break;
        }
      }
      const Action a = random.draw(spec.action, act_rng);
      const StepResult r = env->step(a, rng, obs.data());
      filter->update(a, obs.data(), r.reward);
      if (r.terminated || r.truncated) break;
    }
  }
}

// The task's own filter (what baselines and the analysis read) is every solver's: the same
// belief at every step of random episodes.
TEST_P(Conformance, TheTasksFilterIsTheOneItsSolversPlanOn) {
  const auto task = make_task(GetParam());
  const TaskSpec& spec = task->spec();
  const auto solvers = task->make_solvers();
  auto env = task->make_env();
  Rng rng(8, "conformance", 0), act_rng(8, "conformance_actions", 0);
  RandomAction random;
  std::vector<float> obs(std::max(spec.obs_dim, 1));
  for (const auto& solver : solvers) {
    SCOPED_TRACE(solver->name());
    auto ours = task->make_filter(), theirs = solver->make_filter();
    for (int episode = 0; episode < 3; ++episode) {
      env->reset(rng, obs.data());
      for (auto* f : {ours.get(), theirs.get()}) {
        f->reset();
        f->observe_initial(obs.data());
      }
      for (int t = 0; t < spec.horizon; ++t) {
        ASSERT_EQ(ours->belief(), theirs->belief()) << "t " << t;
        const Action a = random.draw(spec.action, act_rng);
        const StepResult r = env->step(a, rng, obs.data());
        ours->update(a, obs.data(), r.reward);
        theirs->update(a, obs.data(), r.reward);
        if (r.terminated || r.truncated) break;
      }
    }
  }
}

// Every solver solves and plays episodes on its own filter's beliefs with finite values: at a
// parameter's bound an observation can have likelihood 0 under a belief (a perfectly informative
// listen), which a filter must not turn into 0 / 0.
TEST_P(Conformance, EverySolverSolvesAndPlaysWithFiniteValues) {
  const auto task = make_task(GetParam());
  const TaskSpec& spec = task->spec();
  auto env = task->make_env();
  Rng rng(9, "conformance", 0);
  std::vector<float> obs(std::max(spec.obs_dim, 1)), action(std::max(spec.action.dim(), 1));
  for (const auto& solver : task->make_solvers()) {
    SCOPED_TRACE(solver->name());
    solve_within_limits(*solver, GetParam());
    EXPECT_TRUE(std::isfinite(solver->initial_value()));
    auto filter = solver->make_filter();
    for (int episode = 0; episode < 5; ++episode) {
      env->reset(rng, obs.data());
      filter->reset();
      filter->observe_initial(obs.data());
      for (int t = 0; t < spec.horizon; ++t) {
        ASSERT_TRUE(filter->belief().allFinite()) << "t " << t << ": " << filter->belief().transpose();
        Action a{0, nullptr};
        if (spec.action.discrete) {
          a.index = solver->act(filter->belief(), spec.horizon - t);
          ASSERT_GE(a.index, 0);
          ASSERT_LT(a.index, spec.action.n);
        } else {
          solver->act_continuous(filter->belief(), spec.horizon - t, action.data());
          a.values = action.data();
        }
        const StepResult r = env->step(a, rng, obs.data());
        ASSERT_TRUE(std::isfinite(r.reward));
        filter->update(a, obs.data(), r.reward);
        if (r.terminated || r.truncated) break;
      }
    }
  }
}

std::string test_name(const ::testing::TestParamInfo<std::string>& info) {
  std::string n = info.param;
  // A task read from a file is named by the file, not its whole path.
  if (n.rfind("pomdp(", 0) == 0) n = "pomdp_" + n.substr(n.rfind('/') + 1);
  for (auto& c : n)
    if (!std::isalnum(static_cast<unsigned char>(c))) c = '_';
  return n;
}

INSTANTIATE_TEST_SUITE_P(AllTasks, Conformance, ::testing::ValuesIn(all_tasks()), test_name);
INSTANTIATE_TEST_SUITE_P(AtTheirBounds, Conformance, ::testing::ValuesIn(boundary_tasks()), test_name);

}  // namespace metarl
