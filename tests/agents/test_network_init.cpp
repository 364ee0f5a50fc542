// Initial weights, input embeddings and the policy's optional observation input (method §3.1):
// orthogonal recurrent matrices, normc linear rows, embedding layers that exist for both
// agent kinds and receive gradients (the VAE's for the predictive encoder, A2C's for RL²),
// and a policy that reads o_t only when asked.
#include <gtest/gtest.h>

#include "agents/a2c/a2c.h"
#include "agents/policy/network_init.h"
#include "agents/predictive/predictive.h"
#include "agents/predictive/vae_loss.h"
#include "agents/trainer/trainer.h"
#include "core/error.h"
#include "envs/common/registry.h"

namespace metarl {
namespace {

RunConfig config_of(const std::string& task, const std::string& kind, json agent = json::object()) {
  json user = {{"task", task}, {"agent", {{"kind", kind}, {"hidden_size", 24}, {"bottleneck", 4}}}};
  user["agent"].merge_patch(agent);
  return RunConfig::from_json(user, "test");
}

// W W^T = I (rows orthonormal) when W is wide, W^T W = I when it is tall.
double orthogonality_error(const torch::Tensor& w) {
  const torch::Tensor g = w.size(0) <= w.size(1) ? w.matmul(w.t()) : w.t().matmul(w);
  return (g - torch::eye(g.size(0))).abs().max().item<double>();
}

std::map<std::string, torch::Tensor> params_of(const RecurrentAgent& net) {
  std::map<std::string, torch::Tensor> out;
  for (const auto& p : net->named_parameters()) out[p.key()] = p.value();
  return out;
}

}  // namespace

TEST(NetworkInit, RecurrentMatricesAreOrthogonalWithZeroBiases) {
  for (const std::string kind : {"rl2", "predictive"})
    for (const std::string cell : {"rnn", "gru"})
      for (const std::string scheme : {"orthogonal", "authors"}) {
        SCOPED_TRACE(kind + " " + cell + " " + scheme);
        const auto task = make_task("tiger_s08");
        const auto p =
            params_of(make_agent(config_of("tiger_s08", kind, {{"rnn", cell}, {"init", scheme}}), task->spec()));
        for (const char* w : {"rnn.weight_ih_l0", "rnn.weight_hh_l0"}) {
          ASSERT_TRUE(p.count(w)) << w;
          EXPECT_LT(orthogonality_error(p.at(w)), 1e-5) << w;
        }
        for (const char* b : {"rnn.bias_ih_l0", "rnn.bias_hh_l0"}) EXPECT_EQ(p.at(b).abs().max().item<double>(), 0);
      }
  // LibTorch's default is not orthogonal: the test can tell the two apart.
  const auto task = make_task("tiger_s08");
  const auto p = params_of(make_agent(config_of("tiger_s08", "rl2", {{"init", "torch"}}), task->spec()));
  EXPECT_GT(orthogonality_error(p.at("rnn.weight_hh_l0")), 0.1);
  EXPECT_GT(p.at("rnn.bias_hh_l0").abs().max().item<double>(), 0);
}

TEST(NetworkInit, AuthorsSchemeGivesNormcRowsWithZeroBiases) {
  const auto task = make_task("tiger_s08");
  for (const std::string kind : {"rl2", "predictive"}) {
    SCOPED_TRACE(kind);
    const auto authors = params_of(make_agent(config_of("tiger_s08", kind, {{"init", "authors"}}), task->spec()));
    const auto orthogonal = params_of(make_agent(config_of("tiger_s08", kind, {{"init", "orthogonal"}}), task->spec()));
    for (const char* layer : {"bottleneck", "hidden", "actor", "critic"}) {
      const torch::Tensor w = authors.at(std::string(layer) + ".weight");
      const torch::Tensor norms = w.pow(2).sum(1).sqrt();
      EXPECT_LT((norms - kTanhGain).abs().max().item<double>(), 1e-5) << layer;
      EXPECT_EQ(authors.at(std::string(layer) + ".bias").abs().max().item<double>(), 0) << layer;
      // `orthogonal` leaves the Linear layers at LibTorch's default.
      EXPECT_GT(orthogonal.at(std::string(layer) + ".bias").abs().max().item<double>(), 0) << layer;
    }
  }
  EXPECT_THROW(init_scheme_from_name("xavier"), Error);
  EXPECT_THROW(config_of("tiger_s08", "rl2", {{"init", "xavier"}}), Error);
}

TEST(InputEmbedding, LayersExistPerStreamAndFeedTheRecurrentLayer) {
  for (const std::string kind : {"rl2", "predictive", "no_kl", "joint_rl"}) {
    for (const std::string task_id : {"tiger_s08", "bandit", "cart"}) {
      SCOPED_TRACE(kind + " " + task_id);
      const auto task = make_task(task_id);
      const TaskSpec& spec = task->spec();
      const auto p = params_of(make_agent(config_of(task_id, kind, {{"embed_dim", 5}}), spec));
      const int streams = spec.obs_dim > 0 ? 3 : 2;  // the bandits have no observation
      EXPECT_EQ(p.count("embedding.observation.weight"), spec.obs_dim > 0 ? 1U : 0U);
      EXPECT_EQ(p.at("embedding.action.weight").sizes(), (std::vector<int64_t>{5, spec.action.input_width()}));
      EXPECT_EQ(p.at("embedding.reward.weight").sizes(), (std::vector<int64_t>{5, 1}));
      EXPECT_EQ(p.at("rnn.weight_ih_l0").size(1), 5 * streams);
      const auto plain = params_of(make_agent(config_of(task_id, kind, {{"embed_dim", 0}}), spec));
      for (const auto& [name, t] : plain) EXPECT_EQ(name.find("embedding"), std::string::npos) << name;
      EXPECT_EQ(plain.at("rnn.weight_ih_l0").size(1), spec.input_dim());
    }
  }
}

// RL²'s embeddings learn from the A2C loss; the predictive encoder's from the ELBO only (its
// optimizer is the VAE's), and from the policy gradient too under joint_rl.
TEST(InputEmbedding, EmbeddingsReceiveGradientsFromTheirLoss) {
  const auto task = make_task("tiger_s08");
  const TaskSpec& spec = task->spec();
  torch::manual_seed(3);
  const torch::Tensor x = torch::rand({7, 3, spec.input_dim()});
  const torch::Tensor actions = torch::randint(0, 3, {6, 3}, torch::kInt64);
  const torch::Tensor returns = torch::randn({6, 3}), mask = torch::ones({6, 3});
  auto embedding_grad = [](const RecurrentAgent& net) {
    double g = 0;
    for (const auto& p : net->named_parameters())
      if (p.key().rfind("embedding.", 0) == 0 && p.value().grad().defined())
        g += p.value().grad().abs().sum().item<double>();
    return g;
  };
  for (const std::string kind : {"rl2", "predictive", "joint_rl"}) {
    SCOPED_TRACE(kind);
    RecurrentAgent net = make_agent(config_of("tiger_s08", kind, {{"embed_dim", 6}}), spec);
    AgentOutput out = net->forward(x, net->initial_state(3));
    net->zero_grad();
    a2c_loss(out.logits.narrow(0, 0, 6), out.values.narrow(0, 0, 6), actions, returns, mask, 0.5, 0.01)
        .total.backward();
    if (kind == "predictive")
      EXPECT_EQ(embedding_grad(net), 0.0);  // the stop-gradient holds for the embeddings too
    else
      EXPECT_GT(embedding_grad(net), 0.0);
    if (kind == "rl2") continue;
    auto& vae = dynamic_cast<PredictiveNetImpl&>(*net);
    bool in_vae_group = false;
    for (const auto& p : vae.vae_parameters())
      in_vae_group = in_vae_group || p.is_same(net->named_parameters()["embedding.reward.weight"]);
    EXPECT_TRUE(in_vae_group);
    net->zero_grad();
    out = net->forward(x, net->initial_state(3));
    Rng rng(1, "vae", 0);
    const VAESettings settings = make_vae_settings(spec, 0.01, 1.0);
    vae_loss(vae, out.bottleneck.narrow(0, 0, 6), x, mask, standard_normal(rng, {6, 3, 2}), settings).total.backward();
    EXPECT_GT(embedding_grad(net), 0.0);
  }
}

TEST(PolicyObservation, PredictivePolicyReadsTheObservationOnlyWhenAsked) {
  const auto task = make_task("tiger_s08");
  const TaskSpec& spec = task->spec();
  for (const bool policy_obs : {false, true}) {
    RecurrentAgent net = make_agent(config_of("tiger_s08", "predictive", {{"policy_obs", policy_obs}}), spec);
    EXPECT_EQ(params_of(net).at("hidden.weight").size(1), 4 + (policy_obs ? spec.obs_dim : 0));
    // The same belief with another observation: the policy changes only if it reads o_t.
    torch::manual_seed(5);
    const torch::Tensor b = torch::randn({5, 4});
    torch::Tensor heard_left = torch::zeros({5, spec.input_dim()}), heard_right = heard_left.clone();
    heard_left.select(1, 0).fill_(1);
    heard_right.select(1, 1).fill_(1);
    torch::NoGradGuard no_grad;
    const double diff = (net->policy_from_bottleneck(b, heard_left) - net->policy_from_bottleneck(b, heard_right))
                            .abs()
                            .max()
                            .item<double>();
    if (policy_obs)
      EXPECT_GT(diff, 1e-4);
    else
      EXPECT_EQ(diff, 0.0);
  }
  EXPECT_THROW(config_of("tiger_s08", "rl2", {{"policy_obs", true}}), Error);
}

}  // namespace metarl
