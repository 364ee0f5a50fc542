#include "metarl/evaluate.h"

#include <algorithm>

namespace metarl {

EvalStats evaluate(BatchPolicy& policy, const Task& task, int64_t episodes, int num_envs, uint64_t seed,
                   const std::string& stream, bool greedy) {
  EvalStats stats;
  const int n = static_cast<int>(std::min<int64_t>(num_envs, std::max<int64_t>(episodes, 1)));
  VecEnv vec(task, n, seed, stream);
  std::vector<int> actions(n, 0);
  int64_t remaining = episodes;
  while (remaining > 0) {
    vec.reset_all();
    policy.begin(vec);
    while (vec.num_active() > 0) {
      policy.act(vec, greedy, actions.data());
      vec.step(actions.data());
    }
    const int take = static_cast<int>(std::min<int64_t>(remaining, n));
    for (int i = 0; i < take; ++i) {
      stats.episode_return.add(vec.episode_return(i));
      stats.discounted_return.add(vec.discounted_return(i));
      stats.episode_length.add(vec.episode_length(i));
    }
    remaining -= take;
  }
  return stats;
}

void RandomPolicy::act(const VecEnv& vec, bool /*greedy*/, int* actions) {
  for (int i = 0; i < vec.size(); ++i)
    if (vec.active()[i]) actions[i] = static_cast<int>(rng_.below(static_cast<uint64_t>(vec.spec().action.n)));
}

void BayesPolicy::begin(const VecEnv& vec) {
  while (static_cast<int>(filters_.size()) < vec.size()) filters_.push_back(solver_->make_filter());
  for (auto& f : filters_) f->reset();
  last_actions_.assign(vec.size(), -1);
}

void BayesPolicy::act(const VecEnv& vec, bool /*greedy*/, int* actions) {
  const int steps_to_go = vec.spec().horizon - vec.t();
  for (int i = 0; i < vec.size(); ++i) {
    if (!vec.active()[i]) continue;
    const float* row = vec.inputs() + static_cast<size_t>(i) * vec.input_dim();
    if (last_actions_[i] >= 0) filters_[i]->update(Action{last_actions_[i], nullptr}, row, vec.rewards()[i]);
    actions[i] = solver_->act(filters_[i]->belief(), steps_to_go);
    last_actions_[i] = actions[i];
  }
}

}  // namespace metarl
