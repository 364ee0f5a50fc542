// The options the recommended configs add (issue [1/5]), each off by default: with every one
// explicitly off a run trains as it did before they existed (tests/data/before_recipe), and
// each option does what its config key says.
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <tuple>

#include "agents/algorithms/algorithm.h"
#include "agents/policy/reward_onehot.h"
#include "agents/predictive/vae_loss.h"
#include "agents/trainer/checkpoint.h"
#include "agents/trainer/reward_normalizer.h"
#include "agents/trainer/rollout.h"
#include "agents/trainer/run_config.h"
#include "agents/trainer/trainer.h"
#include "core/error.h"
#include "envs/common/registry.h"

namespace metarl {
namespace fs = std::filesystem;

namespace {

fs::path fresh_dir(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("metarl_recipe_" + std::to_string(::getpid()) + "_" + name);
  fs::remove_all(d);
  return d;
}

fs::path recorded(const std::string& run) { return fs::path(METARL_SOURCE_DIR) / "tests/data/before_recipe" / run; }

using Row = std::map<std::string, std::string>;
// metrics.csv as text cells, without the timing columns (the only ones a rerun changes).
std::vector<Row> metrics_cells(const fs::path& run) {
  std::ifstream in(run / "metrics.csv");
  std::string line;
  std::getline(in, line);
  std::vector<std::string> cols;
  std::stringstream hs(line);
  for (std::string c; std::getline(hs, c, ',');) cols.push_back(c);
  std::vector<Row> rows;
  while (std::getline(in, line)) {
    std::stringstream ls(line);
    Row row;
    size_t i = 0;
    for (std::string v; std::getline(ls, v, ','); ++i)
      if (cols.at(i) != "wall_s" && cols.at(i) != "charts/sps") row[cols.at(i)] = v;
    rows.push_back(row);
  }
  return rows;
}

// Every option the recommended configs added, at its off value.
const json& options_off() {
  static const json off = {{"agent", {{"reward_input", "raw"}}},
                           {"train", {{"behaviour", "agent"}, {"anneal_end", 1.0}}}};
  return off;
}

RunConfig config_of(const json& user) { return RunConfig::from_json(user, "test"); }

}  // namespace

TEST(BeforeRecipe, ShortRunsWithEveryNewOptionOffTrainAsBefore) {
  for (const char* name : {"rl2_oracle", "pred_oracle", "pred_tiger", "pred_tiger_ppo_replay"}) {
    SCOPED_TRACE(name);
    // The recorded run's resolved config, less the keys added since: what an older run
    // directory holds.
    json saved = load_saved_config((recorded(name) / "config.json").string());
    json explicit_off = saved;
    explicit_off.merge_patch(options_off());
    const fs::path a = fresh_dir(std::string("off_") + name), b = fresh_dir(std::string("default_") + name);
    train(config_of(explicit_off), a);
    train(config_of(json::parse(std::ifstream(recorded(name) / "user_config.json"))), b);
    const std::vector<Row> now = metrics_cells(a);
    EXPECT_EQ(now, metrics_cells(b)) << "explicitly off and absent must be the same run, bit for bit";
    const std::vector<Row> before = metrics_cells(recorded(name));
    ASSERT_EQ(now.size(), before.size());
    double worst = 0;
    for (size_t r = 0; r < now.size(); ++r) {
      EXPECT_EQ(now[r].at("env_steps"), before[r].at("env_steps")) << "row " << r;
      EXPECT_EQ(std::stod(now[r].at("charts/episode_return")), std::stod(before[r].at("charts/episode_return")));
      // Losses: equal on the recording machine; elsewhere within BeforeSplit's tolerance
      // (another CPU's BLAS sums in another order).
      for (const auto& [col, cell] : before[r]) {
        if (col.rfind("losses/", 0) != 0) continue;
        const double d =
            std::abs(std::stod(now[r].at(col)) - std::stod(cell)) / std::max(1e-2, std::abs(std::stod(cell)));
        worst = std::max(worst, d);
        EXPECT_LT(d, 1e-4) << col << " row " << r;
      }
    }
    std::printf("%s: largest relative loss deviation from the recorded run: %.2e\n", name, worst);
    fs::remove_all(a);
    fs::remove_all(b);
  }
}

// ---- agent.reward_input "onehot" ----

TEST(RewardOneHot, EncodesTheRewardsClassAndNothingAtTheFirstStep) {
  // x = (o: 1 value, a: 2-wide one-hot, r); rewards {-1, 0.5, 2}.
  const RewardOneHot onehot(1, 2, {-1.0F, 0.5F, 2.0F});
  EXPECT_EQ(onehot.output_dim(4), 6);
  const torch::Tensor x = torch::tensor({{0.3F, 0.0F, 0.0F, 0.0F},     // t = 0: no action yet
                                         {0.3F, 1.0F, 0.0F, 0.5F},     // class 1
                                         {-0.2F, 0.0F, 1.0F, 1.9F},    // nearest: class 2
                                         {0.0F, 0.0F, 1.0F, -3.0F}});  // nearest: class 0
  const torch::Tensor want = torch::tensor({{0.3F, 0.0F, 0.0F, 0.0F, 0.0F, 0.0F},
                                            {0.3F, 1.0F, 0.0F, 0.0F, 1.0F, 0.0F},
                                            {-0.2F, 0.0F, 1.0F, 0.0F, 0.0F, 1.0F},
                                            {0.0F, 0.0F, 1.0F, 1.0F, 0.0F, 0.0F}});
  EXPECT_TRUE(torch::equal(onehot.encode(x), want));
  EXPECT_TRUE(torch::equal(onehot.encode(x.unsqueeze(0)), want.unsqueeze(0)));  // any leading dims
  std::vector<float> rows(4 * 6, -7.0F);
  onehot.encode_rows(x.data_ptr<float>(), 4, 4, rows.data(), 6);
  EXPECT_TRUE(torch::equal(torch::from_blob(rows.data(), {4, 6}), want));
}

TEST(RewardOneHot, NeedsAFiniteSetOfRewardsAndDiscreteActions) {
  EXPECT_EQ(reward_onehot_for(make_task("oracle")->spec()).classes(), 11);
  EXPECT_EQ(reward_onehot_for(make_task("tiger_s08")->spec()).classes(), 3);
  EXPECT_THROW(reward_onehot_for(make_task("cart")->spec()), Error);
  try {
    config_of({{"task", "cart"}, {"agent", {{"reward_input", "onehot"}}}});
    FAIL() << "the cart's rewards are not a finite set";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("agent.reward_input"), std::string::npos) << e.what();
  }
}

TEST(RewardOneHot, TheNetworkReadsTheOneHotAndTrains) {
  for (const char* kind : {"rl2", "predictive"}) {
    SCOPED_TRACE(kind);
    const auto task = make_task("oracle");
    const RunConfig raw = config_of({{"task", "oracle"}, {"agent", {{"kind", kind}, {"embed_dim", 0}}}});
    const RunConfig hot =
        config_of({{"task", "oracle"}, {"agent", {{"kind", kind}, {"embed_dim", 0}, {"reward_input", "onehot"}}}});
    const RecurrentAgent a = make_agent(raw, task->spec()), b = make_agent(hot, task->spec());
    // The recurrent layer's input grows from one reward column to one per reward value.
    EXPECT_EQ(a->named_parameters()["rnn.weight_ih_l0"].size(1), task->spec().input_dim());
    EXPECT_EQ(b->named_parameters()["rnn.weight_ih_l0"].size(1), task->spec().input_dim() - 1 + 11);
    // Two rewards 0.1 apart (the oracle's k = 3 and 4) are orthogonal inputs.
    torch::Tensor x = torch::zeros({1, 2, task->spec().input_dim()});
    x.index_put_({0, torch::indexing::Slice(), 10}, 1.0F);  // the oracle arm was pulled
    x.index_put_({0, 0, -1}, 0.3F);
    x.index_put_({0, 1, -1}, 0.4F);
    const torch::Tensor h0 = b->initial_state(2);
    const AgentOutput out = b->forward(x, h0);
    EXPECT_EQ(out.logits.size(-1), 11);
    EXPECT_GT((out.recurrent[0][0] - out.recurrent[0][1]).abs().max().item<float>(), 1e-3F);
    const fs::path dir = fresh_dir(std::string("onehot_") + kind);
    json user = hot.resolved;
    user["train"]["updates"] = 30;
    user["train"]["num_envs"] = 4;
    user["agent"]["hidden_size"] = 8;
    const TrainSummary s = train(config_of(user), dir);
    EXPECT_EQ(s.updates, 30);
    fs::remove_all(dir);
  }
}

// ---- train.behaviour "uniform" ----

TEST(UniformBehaviour, TheVAELearnsAloneWhileThePolicyStaysUntrained) {
  const fs::path dir = fresh_dir("uniform");
  const RunConfig cfg = config_of(json::parse(R"({"task": "oracle", "seed": 5,
      "agent": {"kind": "predictive", "hidden_size": 16, "bottleneck": 4},
      "train": {"behaviour": "uniform", "updates": 300, "num_envs": 16, "log_interval": 300, "checkpoint_interval": 0},
      "vae": {"lr": 0.003}})"));
  train(cfg, dir);
  const auto task = make_task(cfg.task);
  RecurrentAgent before = make_agent(cfg, task->spec()), after = make_agent(cfg, task->spec());
  load_checkpoint(dir / "checkpoints/untrained.pt", *before, {});
  load_checkpoint(dir / "checkpoints/final.pt", *after, {});
  auto b = before->named_parameters(), a = after->named_parameters();
  for (const char* policy : {"hidden.weight", "actor.weight", "critic.bias"})
    EXPECT_TRUE(torch::equal(a[policy], b[policy])) << policy << " must stay untrained";
  for (const char* vae : {"rnn.weight_ih_l0", "bottleneck.weight", "reward_decoder.0.weight"})
    EXPECT_FALSE(torch::equal(a[vae], b[vae])) << vae << " must train";
  // The uniform policy over 11 arms earns 7.93 on average (14,400 episodes here: sem ~ 0.02).
  const std::vector<Row> rows = metrics_cells(dir);
  EXPECT_NEAR(std::stod(rows.back().at("charts/episode_return")), 7.93, 0.15);
  fs::remove_all(dir);
}

TEST(UniformBehaviour, NeedsAVAEThatThePolicyGradientDoesNotTrain) {
  for (const char* kind : {"rl2", "joint_rl"}) {
    try {
      config_of({{"task", "oracle"}, {"agent", {{"kind", kind}}}, {"train", {{"behaviour", "uniform"}}}});
      FAIL() << kind;
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find("train.behaviour"), std::string::npos) << e.what();
    }
  }
  EXPECT_NO_THROW(config_of({{"task", "cart"}, {"agent", {{"kind", "no_kl"}}}, {"train", {{"behaviour", "uniform"}}}}));
}

// ---- no_kl: the KL is logged, not trained ----

TEST(NoKL, AnOverflowedKLLeavesTheLossFinite) {
  const auto task = make_task("oracle");
  const RunConfig cfg = config_of({{"task", "oracle"}, {"agent", {{"kind", "no_kl"}, {"hidden_size", 8}}}});
  RecurrentAgent net = make_agent(cfg, task->spec());
  auto& pred = dynamic_cast<PredictiveNetImpl&>(*net);
  const int L = cfg.bottleneck / 2, T = 3, B = 2, D = task->spec().input_dim();
  torch::Tensor inputs = torch::zeros({T + 1, B, D});
  inputs.index_put_({torch::indexing::Slice(1), torch::indexing::Slice(), 0}, 1.0F);  // arm 1, reward 1
  inputs.index_put_({torch::indexing::Slice(1), torch::indexing::Slice(), -1}, 1.0F);
  // A wide posterior after a narrow one: exp(logvar_q - logvar_p) overflows float32 in the KL.
  torch::Tensor bottleneck = torch::zeros({T, B, 2 * L});
  bottleneck.index_put_({torch::indexing::Slice(0, 1), torch::indexing::Slice(), torch::indexing::Slice(L)}, -200.0F);
  bottleneck.index_put_({torch::indexing::Slice(1), torch::indexing::Slice(), torch::indexing::Slice(L)}, 80.0F);
  bottleneck.requires_grad_(true);
  const VAELoss loss = vae_loss(pred, bottleneck, inputs, torch::ones({T, B}), torch::zeros({T, B, L}),
                                make_vae_settings(task->spec(), 0.0, 1.0));
  EXPECT_FALSE(std::isfinite(loss.kl.item<double>()));
  EXPECT_TRUE(std::isfinite(loss.total.item<double>()));
  loss.total.backward();
  EXPECT_TRUE(torch::isfinite(bottleneck.grad()).all().item<bool>());
}

}  // namespace metarl

// ---- vae.decode "episode", vae.reward_decoder "per_action", vae.free_bits, vae.kl_anneal ----

namespace metarl {
namespace {

struct SyntheticEpisodes {
  torch::Tensor inputs, mask;  // [T + 1, N, D], [T, N]
  std::vector<int> lengths;
};

// Tiger-shaped inputs: each step a random action one-hot, a reward among the task's values and
// a one-hot (or empty) observation; episodes of the given lengths.
SyntheticEpisodes synthetic_tiger(const TaskSpec& spec, std::vector<int> lengths, uint64_t seed) {
  Rng rng(seed);
  const int T = *std::max_element(lengths.begin(), lengths.end()), N = static_cast<int>(lengths.size());
  SyntheticEpisodes e{torch::zeros({T + 1, N, spec.input_dim()}), torch::zeros({T, N}), lengths};
  for (int i = 0; i < N; ++i)
    for (int t = 0; t < lengths[i]; ++t) {
      e.mask[t][i] = 1.0F;
      const torch::Tensor x = e.inputs[t + 1][i];
      const auto o = static_cast<int>(rng.below(spec.obs_dim + 1));
      if (o < spec.obs_dim) x[o] = 1.0F;
      x[spec.obs_dim + static_cast<int>(rng.below(spec.action.n))] = 1.0F;
      x[spec.input_dim() - 1] = static_cast<float>(spec.reward_values[rng.below(spec.reward_values.size())]);
    }
  return e;
}

double class_nll(const torch::Tensor& logits, int cls) { return -torch::log_softmax(logits, -1)[cls].item<double>(); }

}  // namespace
}  // namespace metarl

namespace metarl {

TEST(DecodeEpisode, EachLatentDecodesEveryStepOfItsEpisode) {
  const auto task = make_task("tiger_s08");
  const TaskSpec& spec = task->spec();
  const RunConfig cfg = config_of(
      {{"task", "tiger_s08"}, {"seed", 3}, {"agent", {{"kind", "predictive"}, {"hidden_size", 8}, {"bottleneck", 4}}}});
  RecurrentAgent agent = make_agent(cfg, spec);
  auto& net = dynamic_cast<PredictiveNetImpl&>(*agent);
  const SyntheticEpisodes e = synthetic_tiger(spec, {3, 5, 1}, 7);
  const int T = 5, N = 3, L = 2;
  torch::NoGradGuard no_grad;
  const torch::Tensor b = net.forward(e.inputs.narrow(0, 0, T), net.initial_state(N)).bottleneck;
  VAESettings s = make_vae_settings(spec, 0.01, 1.0);
  const VAELoss step = vae_loss(net, b, e.inputs, e.mask, torch::zeros({T, N, L}), s);
  s.decode_episode = true;
  const VAELoss episode = vae_loss(net, b, e.inputs, e.mask, torch::zeros({T, N, L}), s);
  double reward = 0, obs = 0;
  int count = 0;
  for (int i = 0; i < N; ++i)
    for (int t = 0; t < e.lengths[i]; ++t, ++count) {
      const torch::Tensor mu = b[t][i].narrow(0, 0, L);  // eps = 0: m_t = mu_t
      for (int j = 0; j < e.lengths[i]; ++j) {
        const torch::Tensor next = e.inputs[j + 1][i];
        const torch::Tensor action = next.narrow(0, spec.obs_dim, spec.action.n);
        reward += class_nll(net.decode_reward(mu, action), spec.reward_class(next[-1].item<float>())) / e.lengths[i];
        obs += class_nll(net.decode_obs(mu, action), spec.obs_class(next.data_ptr<float>())) / e.lengths[i];
      }
    }
  EXPECT_NEAR(episode.reward_nll.item<double>(), reward / count, 1e-5);
  EXPECT_NEAR(episode.obs_nll.item<double>(), obs / count, 1e-5);
  EXPECT_DOUBLE_EQ(episode.kl.item<double>(), step.kl.item<double>());  // the KL term is the same
  EXPECT_GT(std::abs(episode.reward_nll.item<double>() - step.reward_nll.item<double>()), 1e-4);
}

TEST(PerActionRewardDecoder, TheActionPicksItsHead) {
  const auto task = make_task("oracle");
  const RunConfig cfg = config_of({{"task", "oracle"},
                                   {"agent", {{"kind", "predictive"}, {"hidden_size", 8}, {"bottleneck", 4}}},
                                   {"vae", {{"reward_decoder", "per_action"}}}});
  RecurrentAgent agent = make_agent(cfg, task->spec());
  auto& net = dynamic_cast<PredictiveNetImpl&>(*agent);
  // The decoder reads the latent alone: L inputs, 11 arms x 11 reward classes out.
  EXPECT_EQ(net.named_parameters()["reward_decoder.0.weight"].size(1), 2);
  EXPECT_EQ(net.named_parameters()["reward_decoder.2.weight"].size(0), 11 * 11);
  const torch::Tensor m = torch::randn({4, 2});
  const torch::Tensor heads = net.named_modules()["reward_decoder"]->as<torch::nn::Sequential>()->forward(m);
  for (int a : {0, 4, 10}) {
    torch::Tensor onehot = torch::zeros({4, 11});
    onehot.select(1, a).fill_(1.0F);
    EXPECT_TRUE(torch::allclose(net.decode_reward(m, onehot), heads.view({4, 11, 11}).select(1, a)));
  }
  EXPECT_THROW(
      config_of({{"task", "cart"}, {"agent", {{"kind", "predictive"}}}, {"vae", {{"reward_decoder", "per_action"}}}}),
      Error);
}

TEST(FreeBits, AKLBelowTheFloorIsNotPushedDown) {
  const auto task = make_task("tiger_s08");
  const RunConfig cfg =
      config_of({{"task", "tiger_s08"}, {"agent", {{"kind", "predictive"}, {"hidden_size", 8}, {"bottleneck", 4}}}});
  RecurrentAgent agent = make_agent(cfg, task->spec());
  auto& net = dynamic_cast<PredictiveNetImpl&>(*agent);
  const SyntheticEpisodes e = synthetic_tiger(task->spec(), {4, 2}, 9);
  const torch::Tensor b = 0.1 * torch::randn({4, 2, 4});
  auto loss_and_grad = [&](double free_bits) {
    const torch::Tensor leaf = b.clone().requires_grad_(true);
    const VAELoss l = vae_loss(net, leaf, e.inputs, e.mask, torch::zeros({4, 2, 2}),
                               make_vae_settings(task->spec(), 0.5, 1.0, free_bits));
    l.total.backward();
    return std::tuple{l, leaf.grad().clone()};
  };
  const auto [plain, plain_grad] = loss_and_grad(0);
  const double kl = plain.kl.item<double>();
  ASSERT_LT(kl, 5.0);
  // Floor above the KL: the term is the constant beta * lambda, and only the decoders' gradient is left.
  const auto [floored, floored_grad] = loss_and_grad(5.0);
  EXPECT_NEAR(floored.total.item<double>(), plain.reward_nll.item<double>() + plain.obs_nll.item<double>() + 0.5 * 5.0,
              1e-5);
  const auto [nll_only, nll_grad] = loss_and_grad(1e9);
  EXPECT_TRUE(torch::allclose(floored_grad, nll_grad));
  EXPECT_FALSE(torch::allclose(floored_grad, plain_grad));
  // Floor below the KL: the plain ELBO.
  const auto [low, low_grad] = loss_and_grad(kl / 2);
  EXPECT_DOUBLE_EQ(low.total.item<double>(), plain.total.item<double>());
}

TEST(KLAnneal, BetaRisesLinearlyOverItsFractionOfTheUpdates) {
  const fs::path dir = fresh_dir("kl_anneal");
  const RunConfig cfg = config_of(json::parse(R"({"task": "tiger_s08",
      "agent": {"kind": "predictive", "hidden_size": 8, "bottleneck": 4},
      "train": {"updates": 41, "num_envs": 4, "log_interval": 10, "checkpoint_interval": 0},
      "vae": {"kl_coef": 0.02, "kl_anneal": 0.5}})"));
  train(cfg, dir);
  const std::vector<Row> rows = metrics_cells(dir);
  ASSERT_EQ(rows.size(), 5u);  // updates 10, 20, 30, 40, 41
  // progress = (update - 1) / 40; beta = 0.02 min(1, progress / 0.5)
  for (const auto& [row, want] : std::vector<std::pair<int, double>>{{0, 0.009}, {1, 0.019}, {2, 0.02}, {4, 0.02}})
    EXPECT_NEAR(std::stod(rows[row].at("charts/kl_coef")), want, 1e-12) << "row " << row;
  fs::remove_all(dir);
  // Its schedule depends on the run's length: such a run cannot be extended.
  json longer = cfg.resolved;
  longer["train"]["updates"] = 60;
  EXPECT_NE(extension_refusal(cfg.resolved, config_of(longer), true).find("vae.kl_anneal"), std::string::npos);
}

// ---- train.anneal_end ----

TEST(AnnealEnd, EveryScheduleReachesItsFinalValueAtItsFractionAndKeepsIt) {
  const fs::path dir = fresh_dir("anneal_end");
  const RunConfig cfg = config_of(json::parse(R"({"task": "tiger_s08",
      "agent": {"kind": "predictive", "hidden_size": 8, "bottleneck": 4},
      "train": {"updates": 41, "num_envs": 4, "log_interval": 10, "checkpoint_interval": 0,
                "lr": 0.001, "lr_final": 0.0002, "anneal_end": 0.25},
      "loss": {"entropy_coef": 0.01, "entropy_coef_final": 0},
      "vae": {"lr": 0.003, "lr_final": 0}})"));
  EXPECT_DOUBLE_EQ(cfg.annealed(0.01, 0, 0.125), 0.005);
  EXPECT_DOUBLE_EQ(cfg.annealed(0.01, 0, 0.5), 0.0);
  EXPECT_DOUBLE_EQ(entropy_coef_at(cfg, 0.125), 0.005);  // the entropy weight: the same schedule
  EXPECT_DOUBLE_EQ(entropy_coef_at(cfg, 0.9), 0.0);
  train(cfg, dir);
  const std::vector<Row> rows = metrics_cells(dir);
  ASSERT_EQ(rows.size(), 5u);  // updates 10, 20, 30, 40, 41
  // progress = (update - 1) / 40, the schedules' position min(1, progress / 0.25): 0.9 at update 10
  EXPECT_NEAR(std::stod(rows[0].at("charts/learning_rate")), 0.001 - 0.9 * 0.0008, 1e-12);
  EXPECT_NEAR(std::stod(rows[0].at("charts/vae_learning_rate")), 0.003 * 0.1, 1e-12);
  for (size_t r = 1; r < rows.size(); ++r) {
    EXPECT_NEAR(std::stod(rows[r].at("charts/learning_rate")), 0.0002, 1e-15) << "row " << r;
    EXPECT_EQ(std::stod(rows[r].at("charts/vae_learning_rate")), 0.0) << "row " << r;
  }
  fs::remove_all(dir);
  const RunConfig whole = config_of(json::parse(R"({"task": "tiger_s08"})"));
  EXPECT_EQ(whole.anneal_end, 1.0);
  for (double p : {0.0, 0.3, 0.77, 1.0}) EXPECT_EQ(whole.annealed(0.7, 0.1, p), 0.7 + p * (0.1 - 0.7));
  EXPECT_THROW(config_of(json::parse(R"({"task": "tiger_s08", "train": {"anneal_end": 0}})")), Error);
}

// ---- loss.normalize_rewards ----

TEST(RewardNormalizer, DividesEachStepByTheRunningStdOfTheDiscountedReturn) {
  const auto task = make_task("bandit");
  VecEnv vec(*task, 2, 1, "test");
  Rollout rollout(vec, 4);
  rollout.steps = 3;
  rollout.lengths = {3, 2};
  const float r[3][2] = {{1, 0}, {0, 1}, {1, 0}};
  for (int t = 0; t < 3; ++t)
    for (int i = 0; i < 2; ++i) rollout.rewards[t][i] = r[t][i];
  RewardNormalizer norm(0.9);
  norm.apply(rollout);
  // Returns so far: t0 (1, 0); t1 (0.9, 1); t2 (1.81) for env 0 alone (env 1 has ended).
  RunningStats want;
  const std::vector<std::vector<double>> returns = {{1, 0}, {0.9, 1}, {1.81}};
  for (int t = 0; t < 3; ++t) {
    for (double g : returns[t]) want.add(g);
    const double scale = 1.0 / std::sqrt(want.variance() + 1e-8);
    for (int i = 0; i < static_cast<int>(returns[t].size()); ++i)
      EXPECT_NEAR(rollout.rewards[t][i].item<double>(), r[t][i] * scale, 1e-6) << t << " " << i;
  }
  EXPECT_EQ(rollout.rewards[2][1].item<float>(), 0.0F);  // past env 1's end: untouched
  EXPECT_EQ(norm.stats().count(), 5);
  EXPECT_NEAR(norm.last_scale(), 1.0 / std::sqrt(want.variance() + 1e-8), 1e-12);
}

}  // namespace metarl
