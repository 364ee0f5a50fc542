#include <gtest/gtest.h>

#include <cmath>

#include "a2c/a2c.h"

namespace metarl {

// Two envs, T = 3, gamma = 0.5. Env 0 runs 3 steps and is truncated (bootstrap V_3 = 2);
// env 1 terminates after 2 steps (its third slot is padding).
class A2CHandCase : public ::testing::Test {
 protected:
  // time-major [T, N]
  const float rewards[6] = {1, 1, 2, -1, 3, 9};
  const float values[8] = {0.5F, 0.2F, 1.0F, 0.4F, 1.5F, 7.0F, 2.0F, 5.0F};
  const int lengths[2] = {3, 2};
  const uint8_t truncated[2] = {1, 0};
};

TEST_F(A2CHandCase, ReturnsBootstrapOnlyAtTruncation) {
  float R[6];
  episode_returns(rewards, values, lengths, truncated, 3, 2, 0.5, true, R);
  // env 0: R2 = 3 + .5*2 = 4, R1 = 2 + .5*4 = 4, R0 = 1 + .5*4 = 3
  EXPECT_FLOAT_EQ(R[0], 3.0F);
  EXPECT_FLOAT_EQ(R[2], 4.0F);
  EXPECT_FLOAT_EQ(R[4], 4.0F);
  // env 1 terminated: R1 = -1, R0 = 1 + .5*(-1) = .5, padding 0
  EXPECT_FLOAT_EQ(R[1], 0.5F);
  EXPECT_FLOAT_EQ(R[3], -1.0F);
  EXPECT_FLOAT_EQ(R[5], 0.0F);
}

TEST_F(A2CHandCase, ReturnsWithoutBootstrap) {
  float R[6];
  episode_returns(rewards, values, lengths, truncated, 3, 2, 0.5, false, R);
  EXPECT_FLOAT_EQ(R[4], 3.0F);
  EXPECT_FLOAT_EQ(R[2], 3.5F);
  EXPECT_FLOAT_EQ(R[0], 2.75F);
  EXPECT_FLOAT_EQ(R[1], 0.5F);
}

TEST_F(A2CHandCase, LossTermsAndGradients) {
  float R[6];
  episode_returns(rewards, values, lengths, truncated, 3, 2, 0.5, true, R);
  const torch::Tensor returns = torch::from_blob(R, {3, 2}).clone();
  torch::Tensor v = torch::from_blob(const_cast<float*>(values), {4, 2}).narrow(0, 0, 3).clone().requires_grad_(true);
  torch::Tensor logits = torch::zeros({3, 2, 2}, torch::requires_grad());  // pi = (1/2, 1/2)
  const torch::Tensor actions = torch::tensor({0, 1, 1, 0, 0, 0}, torch::kInt64).view({3, 2});
  const torch::Tensor mask = torch::tensor({1.F, 1.F, 1.F, 1.F, 1.F, 0.F}).view({3, 2});
  const A2CLoss loss = a2c_loss(logits, v, actions, returns, mask, 0.5, 0.1);
  // delta over the 5 valid steps: 2.5, 3, 2.5 (env 0) and 0.3, -1.4 (env 1)
  const double mean_delta = (2.5 + 3 + 2.5 + 0.3 - 1.4) / 5;
  const double log2 = std::log(2.0);
  EXPECT_NEAR(loss.policy.item<double>(), log2 * mean_delta, 1e-5);
  EXPECT_NEAR(loss.value.item<double>(), 0.5 * (6.25 + 9 + 6.25 + 0.09 + 1.96) / 5, 1e-5);
  EXPECT_NEAR(loss.entropy.item<double>(), log2, 1e-6);
  EXPECT_NEAR(loss.total.item<double>(), log2 * mean_delta + 0.5 * 2.355 - 0.1 * log2, 1e-5);
  loss.total.backward();
  // The policy term treats delta as a constant: dL/dV_t = -beta_V * delta_t / 5.
  const torch::Tensor gv = v.grad();
  EXPECT_NEAR(gv[0][0].item<double>(), -0.5 * 2.5 / 5, 1e-6);
  EXPECT_NEAR(gv[1][1].item<double>(), -0.5 * -1.4 / 5, 1e-6);
  EXPECT_EQ(gv[2][1].item<double>(), 0.0);  // padding
  // dL/dlogit for the taken action a at pi = 1/2: -(1 - 1/2) delta / 5 (entropy gradient is 0 at uniform).
  EXPECT_NEAR(logits.grad()[0][0][0].item<double>(), -0.5 * 2.5 / 5, 1e-6);
  EXPECT_NEAR(logits.grad()[0][0][1].item<double>(), 0.5 * 2.5 / 5, 1e-6);
  EXPECT_EQ(logits.grad()[2][1][0].item<double>(), 0.0);
}

}  // namespace metarl

namespace metarl {

TEST(A2CGaussian, LogProbEntropyAndGradients) {
  // One env, two steps, 1-D actions: mean 0 and 0.5, log_std log(2), actions 1 and -0.5,
  // returns 2 and 1, values 1 and 1.5 -> delta 1 and -0.5.
  torch::Tensor mean = torch::tensor({0.0F, 0.5F}).view({2, 1, 1}).requires_grad_(true);
  torch::Tensor log_std = torch::full({1}, std::log(2.0F), torch::requires_grad());
  const torch::Tensor actions = torch::tensor({1.0F, -0.5F}).view({2, 1, 1});
  const torch::Tensor values = torch::tensor({1.0F, 1.5F}).view({2, 1});
  const torch::Tensor returns = torch::tensor({2.0F, 1.0F}).view({2, 1});
  const torch::Tensor mask = torch::ones({2, 1});
  const A2CLoss loss = a2c_loss(mean, values, actions, returns, mask, 0.5, 0.1, log_std);
  const double s = 2.0, c = 0.5 * std::log(2 * M_PI);
  const double logp0 = -0.5 * std::pow(1.0 / s, 2) - std::log(s) - c;
  const double logp1 = -0.5 * std::pow(-1.0 / s, 2) - std::log(s) - c;
  EXPECT_NEAR(loss.policy.item<double>(), -(logp0 * 1.0 + logp1 * -0.5) / 2, 1e-6);
  EXPECT_NEAR(loss.entropy.item<double>(), 0.5 + c + std::log(s), 1e-6);
  EXPECT_NEAR(loss.value.item<double>(), 0.5 * (1.0 + 0.25) / 2, 1e-6);
  loss.total.backward();
  // d(-logp * delta)/d mean = -(a - mu) / s^2 * delta, averaged over 2 steps.
  EXPECT_NEAR(mean.grad()[0][0][0].item<double>(), -(1.0 / 4) * 1.0 / 2, 1e-6);
  EXPECT_NEAR(mean.grad()[1][0][0].item<double>(), -(-1.0 / 4) * -0.5 / 2, 1e-6);
  // d/d log_std: policy term -(z^2 - 1) delta / 2 summed, entropy term -0.1.
  const double z0 = 0.25, z1 = 0.25;  // z^2 at both steps
  EXPECT_NEAR(log_std.grad()[0].item<double>(), -((z0 - 1) * 1.0 + (z1 - 1) * -0.5) / 2 - 0.1, 1e-6);
}

}  // namespace metarl
