#include "envs/common/evaluate.h"

#include <algorithm>

#include "core/resources.h"

namespace metarl {

void BayesSolver::act_continuous(const Eigen::VectorXd& /*belief*/, int /*steps_to_go*/, float* /*action*/) const {
  throw std::logic_error(name() + ": this solver has discrete actions only");
}

void solve_within_limits(BayesSolver& solver, const std::string& task) {
  check_resources(solver.estimate(), "the " + solver.name() + " solve of " + task);
  solver.solve();
}

EvalStats evaluate(BatchPolicy& policy, const Task& task, int64_t episodes, int num_envs, uint64_t seed,
                   const std::string& stream, bool greedy, Progress* overall, double offset) {
  EvalStats stats;
  // Each episode's return is kept (for paired comparisons); a command holds a few evaluations
  // at once (the agent sampled and greedy, the Bayes agent, the random one).
  constexpr double kHeld = 4;
  check_resources({kHeld * sizeof(double) * static_cast<double>(episodes), 0,
                   std::to_string(episodes) + " episode returns x 8 bytes x " + std::to_string(int(kHeld)) +
                       " evaluations held at once"},
                  "evaluating " + policy.name() + " on " + task.spec().id);
  stats.returns.reserve(static_cast<size_t>(std::max<int64_t>(episodes, 0)));
  const int n = static_cast<int>(std::min<int64_t>(num_envs, std::max<int64_t>(episodes, 1)));
  VecEnv vec(task, n, seed, stream);
  ActionBatch actions = vec.make_actions();
  int64_t remaining = episodes;
  // A large model's belief filter can make this the slowest part of eval and bayes: it
  // reports its progress like a long solve does.
  Progress own("evaluating " + policy.name() + (greedy ? " (greedy)" : "") + " on " + task.spec().id,
               static_cast<double>(episodes));
  Progress& progress = overall ? *overall : own;
  while (remaining > 0) {
    progress.update(offset + static_cast<double>(episodes - remaining));
    vec.reset_all();
    policy.begin(vec);
    while (vec.num_active() > 0) {
      policy.act(vec, greedy, actions);
      vec.step(actions);
    }
    const int take = static_cast<int>(std::min<int64_t>(remaining, n));
    for (int i = 0; i < take; ++i) {
      stats.episode_return.add(vec.episode_return(i));
      stats.returns.push_back(vec.episode_return(i));
      stats.discounted_return.add(vec.discounted_return(i));
      stats.episode_length.add(vec.episode_length(i));
    }
    remaining -= take;
  }
  return stats;
}

void RandomPolicy::act(const VecEnv& vec, bool /*greedy*/, ActionBatch& actions) {
  const ActionSpace& space = vec.spec().action;
  for (int i = 0; i < vec.size(); ++i) {
    if (!vec.active()[i]) continue;
    if (space.discrete) {
      actions.index[i] = static_cast<int>(rng_.below(static_cast<uint64_t>(space.n)));
    } else {
      float* a = actions.row(i, space.dim());
      for (int d = 0; d < space.dim(); ++d) a[d] = static_cast<float>(rng_.uniform(space.low[d], space.high[d]));
    }
  }
}

void BeliefTracker::begin(const VecEnv& vec) {
  while (static_cast<int>(filters_.size()) < vec.size()) filters_.push_back(make_filter_());
  for (int i = 0; i < vec.size(); ++i) {
    filters_[i]->reset();
    filters_[i]->observe_initial(vec.inputs() + static_cast<size_t>(i) * vec.input_dim());
  }
  last_actions_.assign(vec.size(), -1);
}

const BeliefFilter& BeliefTracker::advance(const VecEnv& vec, int i) {
  if (vec.t() > 0) {
    const float* row = vec.inputs() + static_cast<size_t>(i) * vec.input_dim();
    // The input row holds the last action too (the raw values for box actions).
    filters_[i]->update(Action{last_actions_[i], row + vec.spec().obs_dim}, row, vec.rewards()[i]);
  }
  return *filters_[i];
}

void BayesPolicy::act(const VecEnv& vec, bool /*greedy*/, ActionBatch& actions) {
  const int steps_to_go = vec.spec().horizon - vec.t();
  const bool discrete = vec.spec().action.discrete;
  const int dim = vec.spec().action.dim();
  for (int i = 0; i < vec.size(); ++i) {
    if (!vec.active()[i]) continue;
    const Eigen::VectorXd belief = beliefs_.advance(vec, i).belief();
    if (discrete) {
      actions.index[i] = solver_->act(belief, steps_to_go);
      beliefs_.record(i, actions.index[i]);
    } else {
      solver_->act_continuous(belief, steps_to_go, actions.row(i, dim));
    }
  }
}

}  // namespace metarl

namespace metarl {

void GreedyPosteriorPolicy::act(const VecEnv& vec, bool /*greedy*/, ActionBatch& actions) {
  for (int i = 0; i < vec.size(); ++i) {
    if (!vec.active()[i]) continue;
    Eigen::Index best = 0;
    beliefs_.advance(vec, i).expected_rewards().maxCoeff(&best);
    actions.index[i] = static_cast<int>(best);
    beliefs_.record(i, actions.index[i]);
  }
}

void FixedActionPolicy::act(const VecEnv& vec, bool /*greedy*/, ActionBatch& actions) {
  for (int i = 0; i < vec.size(); ++i)
    if (vec.active()[i]) actions.index[i] = action_;
}

std::unique_ptr<BatchPolicy> Task::make_baseline_policy() const {
  if (!spec().action.discrete) return nullptr;  // no simple baseline for continuous control
  return std::make_unique<GreedyPosteriorPolicy>(*this);
}

}  // namespace metarl
