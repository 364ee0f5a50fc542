#include "agents/trainer/reward_normalizer.h"

#include <cmath>

namespace metarl {

void RewardNormalizer::apply(Rollout& rollout) {
  const auto N = static_cast<int64_t>(rollout.lengths.size());
  returns_.assign(static_cast<size_t>(N), 0.0);  // every update's episodes start afresh
  float* r = rollout.rewards.data_ptr<float>();
  for (int t = 0; t < rollout.steps; ++t) {
    for (int64_t i = 0; i < N; ++i) {
      if (t >= rollout.lengths[i]) continue;
      returns_[i] = returns_[i] * discount_ + r[t * N + i];
      stats_.add(returns_[i]);
    }
    // Before two returns there is no variance: unit scale, as Gymnasium's prior of 1.
    const double variance = stats_.count() > 1 ? stats_.variance() : 1.0;
    last_scale_ = 1.0 / std::sqrt(variance + 1e-8);
    for (int64_t i = 0; i < N; ++i)
      if (t < rollout.lengths[i]) r[t * N + i] = static_cast<float>(r[t * N + i] * last_scale_);
  }
}

}  // namespace metarl
