// bench_train's FLOP count (bench/flop_count.h) on small cases counted by hand.
#include <gtest/gtest.h>

#include "flop_count.h"

namespace metarl {
namespace {

// RL², tanh RNN, no embedding: input 3, hidden 2, bottleneck 2, MLP 2, 2 actions; one env,
// one-step episodes. Multiply-adds per step: recurrent layer 2 (3 + 2) = 10, bottleneck
// 2 x 2 = 4, MLP 2 x 2 = 4, actor 2 x 2 = 4, critic 2.
//   acting                 10 + 4 + 4 + 4          = 22 (no critic)
//   the update's pass           4 + 4 + 4 + 2      = 14 (no recurrent forward: the acting states)
//   head backward          2 (actor + critic) + MLP's weights + its input = 12 + 4 + 4 = 20
//   encoder backward       bottleneck 2 x 4 + carry 2 x 2 + W_hh 2 x 2 + W_ih 3 x 2 = 8 + 14 = 22
// 78 multiply-adds, 156 FLOPs.
TEST(FlopCount, RL2OneStepByHand) {
  FlopModel m;
  m.input = 3;
  m.hidden = m.bottleneck = m.mlp = m.actions = 2;
  m.num_envs = 1;
  EXPECT_DOUBLE_EQ(flops_per_update(m, 1.0), 156.0);
  // Twice the steps, twice the work (everything here is per step).
  EXPECT_DOUBLE_EQ(flops_per_update(m, 2.0), 312.0);
}

// The predictive agent, same sizes (latent 1), 2-wide action encoding, decoders of 2 hidden
// units and one reward output, no observation decoder; one env, two-step episodes, the VAE on
// the rollout. Per step: acting 22, the update's pass 14, head backward 2 (4 + 2) + 4 = 16
// (the belief is detached: no carry to it); the VAE per row: decoders 2 x ((1 + 2) + 1) = 8
// forward, x 3 with backward = 24; encoder backward 22 (as above); no encoding (the update's
// pass did it). (22 + 14 + 16 + 24 + 22) x 2 steps = 196 multiply-adds, 392 FLOPs.
TEST(FlopCount, PredictiveTwoStepsByHand) {
  FlopModel m;
  m.predictive = true;
  m.input = 3;
  m.hidden = m.bottleneck = m.mlp = m.actions = 2;
  m.latent = 1;
  m.action_width = 2;
  m.decoder_hidden = 2;
  m.reward_outputs = 1;
  m.num_envs = 1;
  EXPECT_DOUBLE_EQ(flops_per_update(m, 2.0), 392.0);
  // A replayed batch of 3 episodes is encoded first: + 3 x 2 rows x (10 + 4) = 84 multiply-
  // adds, and its decoders and encoder backward run on its 6 rows instead of the rollout's 2.
  m.replay_batch = 3;
  EXPECT_DOUBLE_EQ(flops_per_update(m, 2.0), 2 * (2 * (22 + 14 + 16) + 84 + 6 * (24 + 22)));
}

}  // namespace
}  // namespace metarl
