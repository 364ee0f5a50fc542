#include <gtest/gtest.h>

#include <cmath>

#include "agents/a2c/a2c.h"
#include "agents/trainer/run_config.h"
#include "agents/trainer/trainer.h"
#include "envs/common/registry.h"
#include "envs/common/vec_env.h"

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
  // The trainer's written-out gradient gives the same hand numbers.
  const A2CGradients g = a2c_gradients(logits.detach(), v.detach(), actions, returns, mask, 3, 0.5, 0.1);
  EXPECT_NEAR(g.policy, log2 * mean_delta, 1e-5);
  EXPECT_NEAR(g.values[0][0].item<double>(), -0.5 * 2.5 / 5, 1e-6);
  EXPECT_NEAR(g.logits[0][0][1].item<double>(), 0.5 * 2.5 / 5, 1e-6);
  EXPECT_EQ(g.values[2][1].item<double>(), 0.0);
}

// a2c.loss_mean "horizon" (the authors' averaging): the masked sums over all T x N = 6
// positions, padding included, instead of over the 5 valid steps.
TEST_F(A2CHandCase, MeanOverTheHorizonDividesByEveryPosition) {
  float R[6];
  episode_returns(rewards, values, lengths, truncated, 3, 2, 0.5, true, R);
  const torch::Tensor returns = torch::from_blob(R, {3, 2}).clone();
  const torch::Tensor v = torch::from_blob(const_cast<float*>(values), {4, 2}).narrow(0, 0, 3).clone();
  const torch::Tensor logits = torch::zeros({3, 2, 2});
  const torch::Tensor actions = torch::tensor({0, 1, 1, 0, 0, 0}, torch::kInt64).view({3, 2});
  const torch::Tensor mask = torch::tensor({1.F, 1.F, 1.F, 1.F, 1.F, 0.F}).view({3, 2});
  const A2CGradients g = a2c_gradients(logits, v, actions, returns, mask, 3, 0.5, 0.1, {}, 6.0);
  const double log2 = std::log(2.0);
  const double policy_sum = log2 * (2.5 + 3 + 2.5 + 0.3 - 1.4), value_sum = 0.5 * (6.25 + 9 + 6.25 + 0.09 + 1.96);
  EXPECT_NEAR(g.total, (policy_sum + 0.5 * value_sum - 0.1 * log2 * 5) / 6, 1e-5);
  // The terms as logged stay means over the valid steps.
  EXPECT_NEAR(g.policy, policy_sum / 5, 1e-5);
  EXPECT_NEAR(g.value, value_sum / 5, 1e-5);
  EXPECT_NEAR(g.entropy, log2, 1e-6);
  EXPECT_NEAR(g.values[0][0].item<double>(), -0.5 * 2.5 / 6, 1e-6);
  EXPECT_NEAR(g.logits[0][0][1].item<double>(), 0.5 * 2.5 / 6, 1e-6);
  EXPECT_EQ(g.values[2][1].item<double>(), 0.0);
  EXPECT_THROW(a2c_gradients(logits, v, actions, returns, mask, 3, 0.5, 0.1, {}, -1.0), std::invalid_argument);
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

namespace metarl {

// The trainer's written-out gradient against autograd through a2c_loss, on random inputs with
// ragged episodes, a fully masked env and the extra bootstrap row the trainer's outputs carry.
void expect_gradients_match_autograd(bool gaussian) {
  torch::manual_seed(7);
  const int64_t T = 5, N = 4, A = gaussian ? 2 : 3;
  const torch::Tensor logits = (2 * torch::randn({T + 1, N, A})).requires_grad_(true);
  const torch::Tensor values = torch::randn({T + 1, N}).requires_grad_(true);
  const torch::Tensor log_std = gaussian ? torch::randn({A}).mul(0.5).requires_grad_(true) : torch::Tensor();
  const torch::Tensor actions = gaussian ? torch::randn({T, N, A}) : torch::randint(0, A, {T, N}, torch::kInt64);
  const torch::Tensor returns = 3 * torch::randn({T, N});
  torch::Tensor mask = torch::ones({T, N});
  mask.narrow(0, 2, T - 2).select(1, 1).zero_();  // env 1: 2 steps
  mask.narrow(0, 4, 1).select(1, 2).zero_();      // env 2: 4 steps
  mask.select(1, 3).zero_();                      // env 3: nothing valid
  const A2CLoss reference =
      a2c_loss(logits.narrow(0, 0, T), values.narrow(0, 0, T), actions, returns, mask, 0.5, 0.05, log_std);
  reference.total.backward();
  const A2CGradients g = a2c_gradients(logits, values, actions, returns, mask, T, 0.5, 0.05, log_std);
  EXPECT_NEAR(g.total, reference.total.item<double>(), 1e-5);
  EXPECT_NEAR(g.policy, reference.policy.item<double>(), 1e-5);
  EXPECT_NEAR(g.value, reference.value.item<double>(), 1e-5);
  EXPECT_NEAR(g.entropy, reference.entropy.item<double>(), 1e-5);
  EXPECT_TRUE(torch::allclose(g.logits, logits.grad(), 1e-5, 1e-6)) << (g.logits - logits.grad()).abs().max();
  EXPECT_TRUE(torch::allclose(g.values, values.grad(), 1e-5, 1e-6)) << (g.values - values.grad()).abs().max();
  EXPECT_EQ(g.logits[T].abs().sum().item<double>(), 0.0);  // the bootstrap row
  EXPECT_EQ(g.logits.select(1, 3).abs().sum().item<double>(), 0.0);
  if (gaussian)
    EXPECT_TRUE(torch::allclose(g.log_std, log_std.grad(), 1e-5, 1e-6)) << g.log_std << log_std.grad();
  else
    EXPECT_FALSE(g.log_std.defined());
}

TEST(A2CGradients, CategoricalEqualsAutograd) { expect_gradients_match_autograd(false); }
TEST(A2CGradients, GaussianEqualsAutograd) { expect_gradients_match_autograd(true); }

TEST(A2CGradients, RejectsNonContiguousOutputs) {
  const torch::Tensor logits = torch::zeros({2, 3, 4}).transpose(0, 1);
  EXPECT_THROW(a2c_gradients(logits, torch::zeros({3, 2}), torch::zeros({3, 2}, torch::kInt64), torch::zeros({3, 2}),
                             torch::ones({3, 2}), 3, 0.5, 0.01),
               std::invalid_argument);
}

// method §3.4: the horizon ends the episode. Envs that run to T report `terminated`, and with the
// default config the targets are the plain discounted reward sums, whatever the critic says
// about x_T.
TEST(A2CHorizon, HorizonEndedEpisodesGetPlainDiscountedSums) {
  for (const char* name : {"bandit", "oracle", "tiger_s08", "dynbandit_sym", "cart"}) {
    const auto task = make_task(name);
    const TaskSpec& spec = task->spec();
    const int N = 3, T = spec.horizon;
    VecEnv vec(*task, N, 7, "train");
    vec.reset_all();
    ActionBatch batch = vec.make_actions();
    std::vector<float> rewards(static_cast<size_t>(T) * N, 0.0F);
    int t = 0;
    while (vec.num_active() > 0) {
      for (int i = 0; i < N; ++i) {
        if (spec.action.discrete)
          batch.index[i] = std::string(name) == "tiger_s08" ? 2 : i % spec.action.n;  // Tiger: listen to the end
        else
          batch.row(i, spec.action.dim())[0] = 0.3F;
      }
      vec.step(batch);
      for (int i = 0; i < N; ++i) rewards[static_cast<size_t>(t) * N + i] = vec.rewards()[i];
      ++t;
    }
    ASSERT_EQ(t, T) << name;
    std::vector<int> lengths(N);
    for (int i = 0; i < N; ++i) {
      lengths[i] = vec.episode_length(i);
      EXPECT_EQ(lengths[i], T) << name;
      EXPECT_TRUE(vec.terminated()[i]) << name;
      EXPECT_FALSE(vec.truncated()[i]) << name;
    }
    const std::vector<float> values(static_cast<size_t>(T + 1) * N, 100.0F);  // a critic far off
    const RunConfig config = RunConfig::from_json(json{{"task", name}}, "test");
    EXPECT_FALSE(config.bootstrap_truncation);
    for (const bool bootstrap : {false, true}) {  // nothing is truncated: the option changes nothing
      std::vector<float> R(static_cast<size_t>(T) * N);
      episode_returns(rewards.data(), values.data(), lengths.data(), vec.truncated(), T, N, spec.discount,
                      bootstrap || config.bootstrap_truncation, R.data());
      for (int i = 0; i < N; ++i) {
        double sum = 0;
        for (int k = T - 1; k >= 0; --k) sum = rewards[static_cast<size_t>(k) * N + i] + spec.discount * sum;
        EXPECT_NEAR(R[i], sum, 1e-3 * (1 + std::abs(sum))) << name;
      }
    }
  }
}

}  // namespace metarl

namespace metarl {

// The bootstrap for episodes cut by a time limit: V of the input after each cut episode's
// last step, at row len of that env's column, from the network's own forward; nothing for
// the episodes that ended, and nothing at all when none was cut.
TEST(A2CHorizon, TruncationValuesAreTheCriticAtEachCutEpisodesEnd) {
  const auto task = make_task("tiger_s08");
  const RunConfig config =
      RunConfig::from_json({{"task", "tiger_s08"}, {"agent", {{"kind", "rl2"}, {"hidden_size", 8}}}}, "test");
  RecurrentAgent net = make_agent(config, task->spec());
  torch::manual_seed(2);
  const int64_t T = 5, N = 4, D = task->spec().input_dim();
  const torch::Tensor inputs = torch::randn({T + 1, N, D});
  const std::vector<int> lengths = {5, 2, 3, 4};
  EXPECT_FALSE(truncation_values(*net, inputs, lengths, {0, 0, 0, 0}).defined());
  const torch::Tensor v = truncation_values(*net, inputs, lengths, {1, 0, 1, 0});
  ASSERT_TRUE(v.defined());
  ASSERT_EQ(v.sizes(), torch::IntArrayRef({T + 1, N}));
  torch::NoGradGuard no_grad;
  const torch::Tensor ref = net->forward(inputs, net->initial_state(N)).values;
  for (int64_t t = 0; t <= T; ++t)
    for (int64_t i = 0; i < N; ++i) {
      const bool bootstrap = (i == 0 || i == 2) && t == lengths[i];
      EXPECT_NEAR(v[t][i].item<float>(), bootstrap ? ref[t][i].item<float>() : 0.0F, 1e-6) << t << " " << i;
    }
}

}  // namespace metarl
