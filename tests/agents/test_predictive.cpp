// The predictive agent (method §3.3): KL terms, likelihoods and the ELBO against hand
// computations, the alignment of predictions with the latent that chose the action, the
// stop-gradient, checkpoints of both optimizers, and what the reward decoder learns.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>

#include "agents/a2c/a2c.h"
#include "agents/policy/agent_policy.h"
#include "agents/predictive/episode_buffer.h"
#include "agents/predictive/predictive.h"
#include "agents/predictive/vae_loss.h"
#include "agents/predictive/vae_options.h"
#include "agents/trainer/checkpoint.h"
#include "agents/trainer/trainer.h"
#include "core/error.h"
#include "envs/common/evaluate.h"
#include "envs/common/registry.h"
#include "envs/common/vec_env.h"

namespace metarl {
namespace fs = std::filesystem;

namespace {

fs::path temp_path(const std::string& name) {
  return fs::temp_directory_path() / ("metarl_test_" + std::to_string(::getpid()) + "_" + name);
}

RunConfig predictive_config(const std::string& task, const std::string& kind, json extra = json::object()) {
  json user = {{"task", task}, {"agent", {{"kind", kind}, {"hidden_size", 16}, {"bottleneck", 4}}}};
  user.merge_patch(extra);
  return RunConfig::from_json(user, "test");
}

PredictiveNet tiger_net(bool joint, uint64_t seed = 0) {
  const auto task = make_task("tiger_s08");
  RunConfig c = predictive_config("tiger_s08", joint ? "joint_rl" : "predictive", {{"seed", seed}});
  return PredictiveNet(std::dynamic_pointer_cast<PredictiveNetImpl>(make_agent(c, task->spec())));
}

// KL(N(mq, sq^2) || N(mp, sp^2)) for one dimension, in the standard-deviation form.
double kl_1d(double mq, double sq, double mp, double sp) {
  return std::log(sp / sq) + (sq * sq + (mq - mp) * (mq - mp)) / (2 * sp * sp) - 0.5;
}

}  // namespace

TEST(PredictiveKL, DiagonalGaussiansMatchTheClosedForm) {
  // Two textbook values: a unit shift of the mean, and a doubled standard deviation.
  auto t = [](std::vector<float> v) { return torch::tensor(v); };
  EXPECT_NEAR(gaussian_kl(t({1}), t({0}), t({0}), t({0})).item<double>(), 0.5, 1e-6);
  EXPECT_NEAR(gaussian_kl(t({0}), t({static_cast<float>(std::log(4.0))}), t({0}), t({0})).item<double>(),
              0.5 * (4 - 1 - std::log(4.0)), 1e-6);
  // Hand-picked numbers in two dimensions: the sum of per-dimension closed forms.
  const double expected =
      kl_1d(1.0, std::exp(0.1), 0.3, std::exp(-0.2)) + kl_1d(-0.5, std::exp(-0.5), 0.1, std::exp(0.25));
  EXPECT_NEAR(gaussian_kl(t({1.0F, -0.5F}), t({0.2F, -1.0F}), t({0.3F, 0.1F}), t({-0.4F, 0.5F})).item<double>(),
              expected, 1e-5);
}

TEST(PredictiveKL, FirstStepIsToTheStandardNormalThenToThePreviousPosterior) {
  torch::manual_seed(3);
  const torch::Tensor mu = torch::randn({3, 2, 2}), logvar = torch::randn({3, 2, 2}).requires_grad_(true);
  const torch::Tensor kl = sequential_kl(mu, logvar);
  ASSERT_EQ(kl.sizes(), (std::vector<int64_t>{3, 2}));
  for (int b = 0; b < 2; ++b) {
    double first = 0, second = 0;
    for (int d = 0; d < 2; ++d) {
      const double s0 = std::exp(0.5 * logvar[0][b][d].item<double>()),
                   s1 = std::exp(0.5 * logvar[1][b][d].item<double>());
      first += kl_1d(mu[0][b][d].item<double>(), s0, 0.0, 1.0);
      second += kl_1d(mu[1][b][d].item<double>(), s1, mu[0][b][d].item<double>(), s0);
    }
    EXPECT_NEAR(kl[0][b].item<double>(), first, 1e-4);
    EXPECT_NEAR(kl[1][b].item<double>(), second, 1e-4);
  }
  // The prior q_{t-1} is not detached: KL(q_1 || q_0) moves q_0 too.
  const torch::Tensor g = torch::autograd::grad({kl[1].sum()}, {logvar})[0];
  EXPECT_GT(g[0].abs().sum().item<double>(), 0.0);
  EXPECT_EQ(g[2].abs().sum().item<double>(), 0.0);
}

TEST(PredictiveLikelihood, HandComputedNegativeLogLikelihoods) {
  const torch::Tensor logit = torch::tensor({0.5F, 0.5F}).unsqueeze(-1);
  const torch::Tensor bern = outcome_nll(Likelihood::Bernoulli, logit, torch::tensor({1.0F, 0.0F}), 1.0);
  EXPECT_NEAR(bern[0].item<double>(), std::log1p(std::exp(0.5)) - 0.5, 1e-6);
  EXPECT_NEAR(bern[1].item<double>(), std::log1p(std::exp(0.5)), 1e-6);
  const torch::Tensor cat = outcome_nll(Likelihood::Categorical, torch::tensor({1.0F, 2.0F, 3.0F}).unsqueeze(0),
                                        torch::tensor({int64_t{0}}), 1.0);
  EXPECT_NEAR(cat[0].item<double>(), std::log(1 + std::exp(1.0) + std::exp(2.0)), 1e-5);
  const torch::Tensor gauss = outcome_nll(Likelihood::Gaussian, torch::tensor({0.0F, 1.0F}).unsqueeze(0),
                                          torch::tensor({1.0F, 1.0F}).unsqueeze(0), 2.0);
  // Dimension 1: 1/2 (1/2)^2 + log 2 + 1/2 log 2 pi; dimension 2: no error, only the normalizer.
  EXPECT_NEAR(gauss[0].item<double>(), 0.125 + 2 * (std::log(2.0) + 0.5 * std::log(2 * M_PI)), 1e-5);
}

// A scripted Tiger episode, played step by step as the acting policy does: the ELBO the
// trainer computes from the stored inputs must equal the hand-assembled one in which the
// latent that chose a_t (from x_0..x_t) predicts r_t and o_{t+1}, and not the one from a
// step earlier (the authors' off-by-one).
TEST(PredictiveELBO, MatchesHandComputationWithAlignedLatents) {
  PredictiveNet net = tiger_net(false, 5);
  const auto task = make_task("tiger_s08");
  const TaskSpec& spec = task->spec();
  const int open_left = 0, open_right = 1, listen = 2;
  ASSERT_EQ(spec.action_names[listen], "listen");
  const std::vector<std::vector<int>> script = {{listen, listen, open_left},
                                                {listen, listen, listen, listen, open_right}};
  const int N = 2, D = spec.input_dim(), L = net->options().latent;
  VecEnv vec(*task, N, 11, "test");
  vec.reset_all();
  ActionBatch actions = vec.make_actions();
  std::vector<torch::Tensor> rows, beliefs;
  std::vector<std::vector<float>> rewards(N);
  torch::Tensor h = net->initial_state(N);
  torch::NoGradGuard no_grad;
  for (int t = 0; vec.num_active() > 0; ++t) {
    const torch::Tensor x = torch::from_blob(const_cast<float*>(vec.inputs()), {1, N, D}).clone();
    rows.push_back(x[0]);
    const AgentOutput out = net->forward(x, h);
    h = out.h_last;
    beliefs.push_back(out.bottleneck[0]);
    for (int i = 0; i < N; ++i) actions.index[i] = t < static_cast<int>(script[i].size()) ? script[i][t] : listen;
    std::vector<uint8_t> was_active(vec.active(), vec.active() + N);
    vec.step(actions);
    for (int i = 0; i < N; ++i)
      if (was_active[i]) rewards[i].push_back(vec.rewards()[i]);
  }
  rows.push_back(torch::from_blob(const_cast<float*>(vec.inputs()), {N, D}).clone());
  const int T = static_cast<int>(beliefs.size());
  ASSERT_EQ(T, 5);
  const torch::Tensor inputs = torch::stack(rows);  // [T + 1, N, D]
  torch::Tensor mask = torch::zeros({T, N});
  for (int i = 0; i < N; ++i) mask.narrow(0, 0, static_cast<int64_t>(script[i].size())).select(1, i).fill_(1.0F);
  const double beta = 0.01;
  const VAESettings settings = make_vae_settings(spec, beta, 1.0);
  // eps = 0: m_t = mu_t, so the hand computation is deterministic.
  const torch::Tensor eps = torch::zeros({T, N, L});
  const VAELoss loss = vae_loss(*net, net->forward(inputs.narrow(0, 0, T), net->initial_state(N)).bottleneck, inputs,
                                mask, eps, settings);

  auto hand_elbo = [&](int shift) {  // shift 1: the latent of one step earlier predicts
    double total = 0, reward_nll = 0;
    int count = 0;
    for (int i = 0; i < N; ++i) {
      for (int t = 0; t < static_cast<int>(script[i].size()); ++t) {
        const int src = std::max(t - shift, 0);
        const torch::Tensor mu = beliefs[src][i].narrow(0, 0, L);
        torch::Tensor onehot = torch::zeros({spec.action.n});
        onehot[script[i][t]] = 1.0F;
        const int r_class = spec.reward_class(rewards[i][t]);
        const double r_nll = -torch::log_softmax(net->decode_reward(mu, onehot), -1)[r_class].item<double>();
        const float* next_obs = inputs[t + 1][i].data_ptr<float>();
        const int o_class = spec.obs_class(next_obs);
        const double o_nll = -torch::log_softmax(net->decode_obs(mu, onehot), -1)[o_class].item<double>();
        double kl = 0;
        for (int d = 0; d < L; ++d) {
          const double m1 = beliefs[t][i][d].item<double>(), s1 = std::exp(0.5 * beliefs[t][i][L + d].item<double>());
          const double m0 = t == 0 ? 0.0 : beliefs[t - 1][i][d].item<double>();
          const double s0 = t == 0 ? 1.0 : std::exp(0.5 * beliefs[t - 1][i][L + d].item<double>());
          kl += kl_1d(m1, s1, m0, s0);
        }
        total += r_nll + o_nll + beta * kl;
        reward_nll += r_nll;
        ++count;
      }
    }
    return std::pair{total / count, reward_nll / count};
  };
  const auto [aligned, aligned_reward] = hand_elbo(0);
  EXPECT_NEAR(loss.total.item<double>(), aligned, 1e-5);
  EXPECT_NEAR(loss.reward_nll.item<double>(), aligned_reward, 1e-5);
  const auto [shifted, shifted_reward] = hand_elbo(1);
  EXPECT_GT(std::abs(loss.reward_nll.item<double>() - shifted_reward), 1e-4);
  // The opened doors' rewards (-100 or +10) are in the categorical likelihood's classes.
  EXPECT_GE(spec.reward_class(rewards[0].back()), 0);
}

TEST(PredictiveGradient, PolicyLossReachesTheEncoderOnlyUnderJointRL) {
  for (bool joint : {false, true}) {
    PredictiveNet net = tiger_net(joint);
    const torch::Tensor x = torch::randn({6, 3, make_task("tiger_s08")->spec().input_dim()});
    const AgentOutput out = net->forward(x, net->initial_state(3));
    const torch::Tensor actions = torch::randint(0, 3, {6, 3}, torch::kInt64);
    const torch::Tensor returns = torch::randn({6, 3}), mask = torch::ones({6, 3});
    net->zero_grad();
    a2c_loss(out.logits, out.values, actions, returns, mask, 0.5, 0.01).total.backward();
    double encoder = 0, policy = 0;
    for (const auto& p : net->encoder_parameters())
      if (p.grad().defined()) encoder += p.grad().abs().sum().item<double>();
    for (const auto& p : net->policy_parameters()) policy += p.grad().abs().sum().item<double>();
    EXPECT_GT(policy, 0.0);
    if (joint) {
      EXPECT_GT(encoder, 0.0);
    } else {
      EXPECT_EQ(encoder, 0.0);
    }
  }
}

TEST(PredictiveGradient, ParameterGroupsPartitionTheModel) {
  PredictiveNet net = tiger_net(false);
  size_t policy = net->policy_parameters().size(), vae = net->vae_parameters().size();
  EXPECT_EQ(policy + vae, net->parameters().size());
  const auto cart = make_task("cart");
  PredictiveNet c(
      std::dynamic_pointer_cast<PredictiveNetImpl>(make_agent(predictive_config("cart", "predictive"), cart->spec())));
  EXPECT_EQ(c->policy_parameters().size() + c->vae_parameters().size(), c->parameters().size());
  EXPECT_TRUE(c->log_std().defined());
}

TEST(PredictiveCheckpoint, RoundTripGivesIdenticalActionsValuesAndOptimizers) {
  const auto task = make_task("tiger_s08");
  PredictiveNet a = tiger_net(false, 1), b = tiger_net(false, 2);
  torch::optim::Adam pa(a->policy_parameters(), 1e-3), va(a->vae_parameters(), 1e-3);
  torch::optim::Adam pb(b->policy_parameters(), 1e-3), vb(b->vae_parameters(), 1e-3);
  const torch::Tensor x = torch::randn({5, 4, task->spec().input_dim()});
  const AgentOutput o = a->forward(x, a->initial_state(4));
  (o.values.sum() + o.bottleneck.sum()).backward();
  pa.step();
  va.step();
  TrainingState st;
  st.vae_rng = Rng(9).state();
  const fs::path p = temp_path("pred.pt");
  save_checkpoint(p, *a, {&pa, &va}, st);
  EXPECT_EQ(load_checkpoint(p, *b, {&pb, &vb}).vae_rng, st.vae_rng);
  const AgentOutput ya = a->forward(x, a->initial_state(4)), yb = b->forward(x, b->initial_state(4));
  EXPECT_TRUE(torch::equal(ya.logits, yb.logits));
  EXPECT_TRUE(torch::equal(ya.values, yb.values));
  EXPECT_TRUE(torch::equal(ya.bottleneck, yb.bottleneck));
  // Same gradient step from both loaded optimizers: same parameters.
  for (auto* net : {&a, &b}) {
    (*net)->zero_grad();
    const AgentOutput y = (*net)->forward(x, (*net)->initial_state(4));
    (y.values.sum() + y.bottleneck.pow(2).sum()).backward();
  }
  pa.step(), va.step(), pb.step(), vb.step();
  const auto qa = a->parameters(), qb = b->parameters();
  for (size_t k = 0; k < qa.size(); ++k) EXPECT_TRUE(torch::equal(qa[k], qb[k])) << k;
  // The acting policy sees the same actions.
  AgentPolicy acting_a(a.ptr(), "predictive", 7, "eval_actions"), acting_b(b.ptr(), "predictive", 7, "eval_actions");
  const EvalStats sa = evaluate(acting_a, *task, 200, 8, 3, "eval", false);
  const EvalStats sb = evaluate(acting_b, *task, 200, 8, 3, "eval", false);
  EXPECT_EQ(sa.episode_return.mean(), sb.episode_return.mean());
  // An RL²-shaped archive has no VAE optimizer to load.
  save_checkpoint(p, *a, {&pa}, st);
  EXPECT_THROW(load_checkpoint(p, *b, {&pb, &vb}), Error);
  fs::remove(p);
}

// Both learning rates follow their linear schedules from the first update to the last:
// metrics.csv's rows (one per update here) show them.
TEST(PredictiveTraining, LearningRatesAnnealToTheirFinalValues) {
  const fs::path dir = temp_path("lr_schedule");
  fs::remove_all(dir);
  RunConfig config = predictive_config(
      "tiger_s08", "predictive",
      {{"train", {{"updates", 3}, {"lr", 1e-3}, {"lr_final", 2e-4}, {"log_interval", 1}, {"checkpoint_interval", 0}}},
       {"vae", {{"lr", 3e-3}, {"lr_final", 5e-4}}}});
  train(config, dir);
  std::ifstream csv(dir / "metrics.csv");
  std::string line;
  std::getline(csv, line);
  std::vector<std::string> header;
  for (std::stringstream ss(line); std::getline(ss, line, ',');) header.push_back(line);
  const auto column = [&](const std::string& name) {
    return static_cast<size_t>(std::find(header.begin(), header.end(), name) - header.begin());
  };
  const size_t lr = column("charts/learning_rate"), vae_lr = column("charts/vae_learning_rate");
  ASSERT_LT(lr, header.size());
  ASSERT_LT(vae_lr, header.size());
  const std::vector<std::pair<double, double>> expected = {{1e-3, 3e-3}, {6e-4, 1.75e-3}, {2e-4, 5e-4}};
  for (const auto& [want_lr, want_vae_lr] : expected) {
    ASSERT_TRUE(std::getline(csv, line));
    std::vector<double> row;
    for (std::stringstream ss(line); std::getline(ss, line, ',');) row.push_back(std::stod(line));
    EXPECT_NEAR(row.at(lr), want_lr, 1e-12);
    EXPECT_NEAR(row.at(vae_lr), want_vae_lr, 1e-12);
  }
  fs::remove_all(dir);
  // -1 (the default) keeps vae.lr constant.
  EXPECT_EQ(VAEOptions::from(predictive_config("tiger_s08", "predictive", {{"vae", {{"lr", 3e-3}}}})).lr_final, 3e-3);
}

TEST(EpisodeBuffer, KeepsTheMostRecentEpisodesAndMasksTheirLengths) {
  EpisodeBuffer buffer(3, 4, 2);
  // Four episodes of lengths 1..4 with inputs marking (episode, step).
  torch::Tensor inputs = torch::zeros({5, 4, 2});
  for (int i = 0; i < 4; ++i)
    for (int t = 0; t < 5; ++t) inputs[t][i][0] = static_cast<float>(10 * i + t);
  buffer.add(inputs, {1, 2, 3, 4});
  EXPECT_EQ(buffer.size(), 3);
  Rng rng(1);
  const EpisodeBatch all = buffer.sample(10, rng);  // every stored episode: 1, 2, 3 (0 was overwritten)
  ASSERT_EQ(all.mask.size(1), 3);
  EXPECT_EQ(all.mask.size(0), 4);
  EXPECT_EQ(all.mask.sum().item<double>(), 2 + 3 + 4);
  std::vector<double> firsts;
  for (int j = 0; j < 3; ++j) firsts.push_back(all.inputs[0][j][0].item<double>());
  std::sort(firsts.begin(), firsts.end());
  EXPECT_EQ(firsts, (std::vector<double>{10, 20, 30}));
  const EpisodeBatch two = buffer.sample(2, rng);
  EXPECT_EQ(two.mask.size(1), 2);
  EXPECT_NE(two.inputs[0][0][0].item<double>(), two.inputs[0][1][0].item<double>());
}

// After training on `bandit`, the reward decoder's success probability for each arm is the
// Beta posterior mean (s + 1) / (n + 2) of the history the encoder has seen.
TEST(PredictiveTraining, BanditRewardDecoderLearnsTheBetaPosteriorMean) {
  const fs::path dir = temp_path("bandit_decoder");
  fs::remove_all(dir);
  // GRU and a VAE learning rate of 3e-3 leave the tanh RNN's plateau (reward NLL ~0.64, the
  // posterior-predictive optimum under this policy is ~0.56) within a few hundred updates.
  RunConfig config = predictive_config(
      "bandit", "predictive",
      {{"seed", 1},
       {"agent", {{"rnn", "gru"}, {"hidden_size", 64}, {"bottleneck", 8}}},
       {"train", {{"updates", 1000}, {"num_envs", 32}, {"log_interval", 100}, {"checkpoint_interval", 0}}},
       {"vae", {{"lr", 3e-3}}}});
  train(config, dir);
  const auto task = make_task("bandit");
  auto net = std::dynamic_pointer_cast<PredictiveNetImpl>(make_agent(config, task->spec()));
  load_checkpoint(dir / "checkpoints" / "final.pt", *net, {});
  fs::remove_all(dir);

  torch::NoGradGuard no_grad;
  const int N = 200, L = net->options().latent;
  VecEnv vec(*task, N, 77, "test");
  vec.reset_all();
  AgentPolicy policy(net, "predictive", 77, "test_actions");
  policy.begin(vec);
  ActionBatch actions = vec.make_actions();
  std::vector<std::array<int, 4>> counts(N, {0, 0, 0, 0});  // n1, s1, n2, s2
  torch::Tensor h = net->initial_state(N);
  double error = 0, prior_error = 0;
  int64_t samples = 0;
  Rng noise(5);
  while (vec.num_active() > 0) {
    const torch::Tensor x = torch::from_blob(const_cast<float*>(vec.inputs()), {1, N, vec.input_dim()});
    const AgentOutput out = net->forward(x, h);
    h = out.h_last;
    // E_q[sigmoid(decoder(m, a))] by Monte Carlo over the posterior.
    const torch::Tensor mu = net->mu(out.bottleneck[0]), sd = torch::exp(0.5 * net->logvar(out.bottleneck[0]));
    for (int a = 0; a < 2; ++a) {
      torch::Tensor onehot = torch::zeros({N, 2});
      onehot.select(1, a).fill_(1.0F);
      torch::Tensor p = torch::zeros({N});
      for (int k = 0; k < 32; ++k)
        p += torch::sigmoid(net->decode_reward(mu + sd * standard_normal(noise, {N, L}), onehot).squeeze(-1)) / 32;
      for (int i = 0; i < N; ++i) {
        const double beta_mean = (counts[i][2 * a + 1] + 1.0) / (counts[i][2 * a] + 2.0);
        error += std::abs(p[i].item<double>() - beta_mean);
        prior_error += std::abs(0.5 - beta_mean);
        ++samples;
      }
    }
    policy.act(vec, false, actions);
    vec.step(actions);
    for (int i = 0; i < N; ++i) {
      counts[i][2 * actions.index[i]] += 1;
      counts[i][2 * actions.index[i] + 1] += vec.rewards()[i] > 0.5F ? 1 : 0;
    }
  }
  const double mean_error = error / static_cast<double>(samples);
  RecordProperty("mean_abs_error", std::to_string(mean_error));
  std::printf("reward decoder vs Beta posterior mean: mean |error| %.4f (prior mean 1/2: %.4f)\n", mean_error,
              prior_error / static_cast<double>(samples));
  EXPECT_LT(mean_error, 0.05);
  // Not trivially satisfied: the prior mean 1/2, ignoring the history, is far off.
  EXPECT_GT(prior_error / static_cast<double>(samples), 0.1);
}

}  // namespace metarl
