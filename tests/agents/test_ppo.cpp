// PPO (agents/ppo): the lambda-returns against hand-computed values and A2C's returns, the
// written-out gradient against autograd of the same loss, the clip, and the update against
// A2C's where PPO reduces to it.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <vector>

#include "agents/a2c/a2c.h"
#include "agents/ppo/ppo.h"
#include "agents/trainer/checkpoint.h"
#include "agents/trainer/trainer.h"
#include "core/rng.h"
#include "envs/common/registry.h"

namespace metarl {
namespace fs = std::filesystem;

TEST(PPO, LambdaReturnsMatchAHandComputedCase) {
  // One episode of 3 steps: rewards 1, 2, 3; V = 0.5, 1, 2; gamma 0.9, lambda 0.5.
  // delta = 1.4, 2.8, 1; A_2 = 1, A_1 = 2.8 + 0.45 = 3.25, A_0 = 1.4 + 0.45 * 3.25 = 2.8625,
  // so G = A + V = 3.3625, 4.25, 3.
  const std::vector<float> rewards = {1, 2, 3}, values = {0.5F, 1, 2, 0};
  const std::vector<int> lengths = {3};
  const std::vector<uint8_t> truncated = {0};
  std::vector<float> G(3);
  lambda_returns(rewards.data(), values.data(), lengths.data(), truncated.data(), 3, 1, 0.9, 0.5, false, G.data());
  EXPECT_NEAR(G[0], 3.3625, 1e-6);
  EXPECT_NEAR(G[1], 4.25, 1e-6);
  EXPECT_NEAR(G[2], 3.0, 1e-6);
  // Cut by a time limit after 2 steps with V(x_2) = 2 bootstrapped: G_1 = 2 + 0.9 * 2 = 3.8,
  // G_0 = 1 + 0.9 (0.5 * 1 + 0.5 * 3.8) = 3.16; the third row lies past the end.
  const std::vector<int> cut = {2};
  const std::vector<uint8_t> was_truncated = {1};
  lambda_returns(rewards.data(), values.data(), cut.data(), was_truncated.data(), 3, 1, 0.9, 0.5, true, G.data());
  EXPECT_NEAR(G[0], 3.16, 1e-6);
  EXPECT_NEAR(G[1], 3.8, 1e-6);
  EXPECT_EQ(G[2], 0.0F);
}

TEST(PPO, LambdaOneGivesTheA2CReturnsBitForBit) {
  const int T = 7, N = 5;
  Rng rng(3);
  std::vector<float> rewards(T * N), values((T + 1) * N);
  for (float& r : rewards) r = static_cast<float>(rng.normal());
  for (float& v : values) v = static_cast<float>(rng.normal());
  const std::vector<int> lengths = {7, 3, 0, 5, 7};
  const std::vector<uint8_t> truncated = {0, 1, 0, 1, 0};
  for (bool bootstrap : {false, true}) {
    std::vector<float> a2c(T * N), ppo(T * N);
    episode_returns(rewards.data(), values.data(), lengths.data(), truncated.data(), T, N, 0.95, bootstrap, a2c.data());
    lambda_returns(rewards.data(), values.data(), lengths.data(), truncated.data(), T, N, 0.95, 1.0, bootstrap,
                   ppo.data());
    for (int k = 0; k < T * N; ++k) EXPECT_EQ(a2c[k], ppo[k]) << "row " << k << " bootstrap " << bootstrap;
  }
}

namespace {

// The PPO loss as LibTorch ops in double, for autograd.
torch::Tensor reference_loss(const torch::Tensor& logits, const torch::Tensor& values, const torch::Tensor& actions,
                             const torch::Tensor& old_lp, const torch::Tensor& adv, const torch::Tensor& ret,
                             const torch::Tensor& old_v, const PPOSettings& s, const torch::Tensor& log_std) {
  torch::Tensor lp, entropy;
  if (log_std.defined()) {
    const torch::Tensor z = (actions.to(torch::kDouble) - logits) * torch::exp(-log_std);
    lp = (-0.5 * z.pow(2) - log_std - 0.5 * std::log(2 * M_PI)).sum(-1);
    entropy = (0.5 + 0.5 * std::log(2 * M_PI) + log_std).sum().expand({logits.size(0)});
  } else {
    const torch::Tensor log_p = torch::log_softmax(logits, -1);
    lp = log_p.gather(1, actions.unsqueeze(1)).squeeze(1);
    entropy = -(log_p.exp() * log_p).sum(-1);
  }
  const torch::Tensor r = torch::exp(lp - old_lp);
  const torch::Tensor surr = torch::min(r * adv, torch::clamp(r, 1 - s.clip, 1 + s.clip) * adv);
  const torch::Tensor vc = old_v + torch::clamp(values - old_v, -s.value_clip, s.value_clip);
  const torch::Tensor value = (0.5 * torch::max((values - ret).pow(2), (vc - ret).pow(2))).mean();
  return -surr.mean() + s.value_coef * value - s.entropy_coef * entropy.mean();
}

void expect_gradients_match_autograd(bool gaussian) {
  const int64_t K = 40, A = 3;
  torch::manual_seed(7);
  const torch::Tensor logits = torch::randn({K, A});
  const torch::Tensor values = torch::randn({K});
  const torch::Tensor log_std = gaussian ? torch::randn({A}) * 0.3 : torch::Tensor();
  const torch::Tensor actions = gaussian ? torch::randn({K, A}) : torch::randint(0, A, {K}, torch::kInt64);
  // Old log-probs spread around the new ones, so that ratios fall on both sides of the clip.
  const torch::Tensor old_lp = action_log_probs(logits, actions, log_std) + torch::randn({K}, torch::kDouble) * 0.4;
  const torch::Tensor adv = torch::randn({K}, torch::kDouble);
  const torch::Tensor ret = torch::randn({K}), old_v = values + torch::randn({K}) * 0.5;
  PPOSettings s;
  s.clip = 0.2;
  s.value_clip = 0.3;
  s.value_coef = 0.7;
  s.entropy_coef = 0.05;
  const PPOGradients g = ppo_gradients(logits, values, actions, old_lp, adv, ret, old_v, s, log_std);
  EXPECT_GT(g.clip_fraction, 0.1);
  EXPECT_LT(g.clip_fraction, 0.9);
  const torch::Tensor l = logits.to(torch::kDouble).requires_grad_(), v = values.to(torch::kDouble).requires_grad_();
  const torch::Tensor ls = gaussian ? log_std.to(torch::kDouble).requires_grad_() : torch::Tensor();
  const torch::Tensor loss =
      reference_loss(l, v, actions, old_lp, adv, ret.to(torch::kDouble), old_v.to(torch::kDouble), s, ls);
  loss.backward();
  EXPECT_NEAR(g.total, loss.item<double>(), 1e-6);
  EXPECT_TRUE(torch::allclose(g.logits.to(torch::kDouble), l.grad(), 1e-5, 1e-7));
  EXPECT_TRUE(torch::allclose(g.values.to(torch::kDouble), v.grad(), 1e-5, 1e-7));
  if (gaussian) {
    EXPECT_TRUE(torch::allclose(g.log_std.to(torch::kDouble), ls.grad(), 1e-5, 1e-7));
  }
}

}  // namespace

TEST(PPO, GradientsEqualAutogradOfTheLoss) {
  expect_gradients_match_autograd(false);
  expect_gradients_match_autograd(true);
}

TEST(PPO, TheClipStopsTheGradientPastTheBound) {
  // Four rows of one two-action policy (p = 1/2 each, action 0 taken): the ratio is 1.5 or
  // 0.5 against a clip of 0.2, the advantage +1 or -1. Only where the ratio has moved past
  // the clip in the advantage's direction (1.5 with A > 0, 0.5 with A < 0) is the gradient 0.
  const torch::Tensor logits = torch::zeros({4, 2}), values = torch::zeros({4});
  const torch::Tensor actions = torch::zeros({4}, torch::kInt64);
  const double lp = std::log(0.5);
  const torch::Tensor old_lp =
      torch::tensor({lp - std::log(1.5), lp - std::log(1.5), lp - std::log(0.5), lp - std::log(0.5)}, torch::kDouble);
  const torch::Tensor adv = torch::tensor({1.0, -1.0, 1.0, -1.0}, torch::kDouble);
  PPOSettings s;
  s.clip = 0.2;
  s.value_coef = 0;
  const PPOGradients g = ppo_gradients(logits, values, actions, old_lp, adv, values, values, s);
  const auto row = [&](int k) { return g.logits[k][0].item<float>(); };
  EXPECT_EQ(row(0), 0.0F);  // r = 1.5 > 1.2, A > 0: clipped
  EXPECT_NE(row(1), 0.0F);  // r = 1.5, A < 0: the unclipped term is the minimum
  EXPECT_NE(row(2), 0.0F);  // r = 0.5, A > 0: likewise
  EXPECT_EQ(row(3), 0.0F);  // r = 0.5 < 0.8, A < 0: clipped
  // d(-r A / 4)/dz_0 = r A (p_0 - 1) / 4 = 1.5 * -1 * -0.5 / 4.
  EXPECT_NEAR(row(1), 0.1875, 1e-7);
  EXPECT_DOUBLE_EQ(g.clip_fraction, 1.0);  // every ratio lies outside [0.8, 1.2]
  // Without the clip every row has its gradient.
  s.clip = 0;
  const PPOGradients plain = ppo_gradients(logits, values, actions, old_lp, adv, values, values, s);
  for (int k = 0; k < 4; ++k) EXPECT_NE(plain.logits[k][0].item<float>(), 0.0F);
}

namespace {

fs::path fresh_dir(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("metarl_test_ppo_" + std::to_string(::getpid()) + "_" + name);
  fs::remove_all(d);
  return d;
}

std::vector<torch::Tensor> final_parameters(const fs::path& run, const RunConfig& cfg) {
  RecurrentAgent net = make_agent(cfg, make_task(cfg.task)->spec());
  load_checkpoint(run / "checkpoints" / "final.pt", *net, {});
  std::vector<torch::Tensor> out;
  for (const auto& p : net->parameters()) out.push_back(p.detach().clone());
  return out;
}

}  // namespace

// One epoch, one minibatch, lambda = 1, no clipping, no normalization: the rollout's ratio is
// exactly 1, the lambda-returns are A2C's and so is every gradient, bit for bit; the weights
// after a dozen updates (and so every rollout) are the same.
TEST(PPO, OneEpochOneMinibatchLambdaOneNoClipIsTheA2CUpdate) {
  const char* cases[] = {
      R"({"task": "tiger_s08", "agent": {"hidden_size": 16}})",
      R"({"task": "bandit", "agent": {"kind": "predictive", "hidden_size": 16}})",
      R"({"task": "bandit", "agent": {"kind": "joint_rl", "rnn": "gru", "hidden_size": 16}})",
      R"({"task": "tiger_s08", "agent": {"kind": "predictive", "hidden_size": 16},
          "vae": {"buffer_episodes": 40, "batch_episodes": 5, "steps_per_update": 2}})",
      R"({"task": "cart", "agent": {"hidden_size": 16}})",
      R"({"task": "cart", "agent": {"kind": "predictive", "rnn": "gru", "hidden_size": 16}})",
  };
  for (const char* c : cases) {
    SCOPED_TRACE(c);
    json user = json::parse(c);
    user["train"] = {{"updates", 12}, {"num_envs", 6}, {"log_interval", 4}, {"checkpoint_interval", 0}};
    const RunConfig a2c = RunConfig::from_json(user, "test");
    user["train"]["algorithm"] = "ppo";
    user["ppo"] = {{"epochs", 1}, {"minibatches", 1},  {"gae_lambda", 1.0},
                   {"clip", 0.0}, {"value_clip", 0.0}, {"normalize_advantages", false}};
    const RunConfig ppo = RunConfig::from_json(user, "test");
    const fs::path da = fresh_dir("a2c"), dp = fresh_dir("ppo");
    train(a2c, da);
    train(ppo, dp);
    const auto pa = final_parameters(da, a2c), pp = final_parameters(dp, ppo);
    ASSERT_EQ(pa.size(), pp.size());
    for (size_t i = 0; i < pa.size(); ++i) EXPECT_TRUE(torch::equal(pa[i], pp[i])) << "parameter " << i;
    fs::remove_all(da);
    fs::remove_all(dp);
  }
}

}  // namespace metarl
