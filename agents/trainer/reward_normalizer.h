#pragma once
// loss.normalize_rewards: the rewards of the policy's loss targets divided by a running
// standard deviation of the discounted return (VariBAD's norm_rew_for_policy, Gymnasium's
// NormalizeReward). One scale for every reward, updated step by step as the returns come in,
// so that the policy and value losses keep a steady size while the returns change during
// training. The VAE and the network input keep the raw rewards. The statistics live in the
// checkpoints, so a resumed run continues bit for bit.
#include "agents/trainer/rollout.h"
#include "core/stats.h"

namespace metarl {

class RewardNormalizer {
 public:
  explicit RewardNormalizer(double discount) : discount_(discount) {}
  // Scales rollout.rewards in place over each episode's live steps: at step t every env's
  // discounted return so far joins the statistics, then step t's rewards are divided by
  // sqrt(variance + 1e-8) (the variance taken as 1 until there are two returns).
  void apply(Rollout& rollout);
  // The factor the last step's rewards were multiplied by (1 before any).
  double last_scale() const { return last_scale_; }
  const RunningStats& stats() const { return stats_; }
  void restore(const RunningStats& stats) { stats_ = stats; }

 private:
  double discount_;
  RunningStats stats_;
  double last_scale_ = 1.0;
  std::vector<double> returns_;
};

}  // namespace metarl
