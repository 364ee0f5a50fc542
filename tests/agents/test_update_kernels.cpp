// The update's hand-written kernels against the LibTorch ops they replace, under autograd
// in double: the VAE loss (vae_kernel.h) for every likelihood the tasks use and each option
// it covers, over episodes of different lengths, one step (T = 1) and an empty episode.
#include <gtest/gtest.h>

#include <limits>
#include <string>
#include <tuple>
#include <vector>

#include "agents/blas/gemm.h"
#include "agents/kinds/kind_registry.h"
#include "agents/policy/policy_head_kernel.h"
#include "agents/policy/reward_onehot.h"
#include "agents/predictive/predictive.h"
#include "agents/predictive/vae_kernel.h"
#include "agents/predictive/vae_loss.h"
#include "agents/predictive/vae_options.h"
#include "agents/trainer/run_config.h"
#include "envs/common/registry.h"

namespace metarl {
namespace {

struct VAECase {
  std::string task;
  std::vector<int> lengths;
  double kl_coef = 0.01, free_bits = 0.0, gaussian_std = 1.0;
  bool decode_episode = false, per_action = false;
  int latent = 2;
};

PredictiveNet double_net(const TaskSpec& spec, const VAECase& c) {
  PredictiveOptions o;
  o.input_dim = spec.input_dim();
  o.continuous = !spec.action.discrete;
  o.num_actions = spec.action.discrete ? spec.action.n : spec.action.dim();
  o.action_width = spec.action.input_width();
  o.hidden_size = 6;
  o.latent = c.latent;
  o.decoder_hidden = 5;
  o.reward_likelihood = spec.reward_likelihood;
  o.reward_classes = static_cast<int>(spec.reward_values.size());
  o.reward_per_action = c.per_action;
  o.obs_likelihood = spec.obs_likelihood;
  o.obs_dim = spec.obs_dim;
  PredictiveNet net(o);
  net->to(torch::kDouble);
  return net;
}

// Random next-step inputs [K, D]; rewards at the task's values (and off them), some
// observations all zero (the categorical "no observation" class).
torch::Tensor next_inputs(const TaskSpec& spec, int64_t K) {
  torch::Tensor next = torch::randn({K, spec.input_dim()}, torch::kDouble);
  const int64_t reward_col = spec.obs_dim + spec.action.input_width();
  for (int64_t k = 0; k < K; ++k) {
    if (!spec.reward_values.empty() && k % 2 == 0)
      next[k][reward_col] = spec.reward_values[k % spec.reward_values.size()];
    if (spec.obs_dim > 0 && k % 3 == 0) next[k].narrow(0, 0, spec.obs_dim).zero_();
  }
  return next;
}

void expect_kernel_equals_reference(const VAECase& c) {
  SCOPED_TRACE(c.task + (c.decode_episode ? " episode" : "") + (c.per_action ? " per_action" : "") + " kl " +
               std::to_string(c.kl_coef) + " free_bits " + std::to_string(c.free_bits));
  torch::manual_seed(5);
  const TaskSpec spec = make_task(c.task)->spec();
  PredictiveNet net = double_net(spec, c);
  const PackedSteps steps = pack_episodes(c.lengths);
  const int64_t K = steps.rows(), L = c.latent;
  VAESettings s = make_vae_settings(spec, c.kl_coef, c.gaussian_std, c.free_bits);
  s.decode_episode = c.decode_episode;
  ASSERT_TRUE(vae_kernel_covers(s));
  const torch::Tensor b0 = torch::randn({K, 2 * L}, torch::kDouble), next = next_inputs(spec, K),
                      eps = torch::randn({K, L}, torch::kDouble);
  const auto params = [&] {
    std::vector<torch::Tensor> p;
    for (const DecoderWeights& d : {net->reward_decoder_weights(), net->obs_decoder_weights()})
      if (d.defined()) p.insert(p.end(), {d.w1, d.b1, d.w2, d.b2});
    return p;
  }();
  // A non-unit upstream gradient: the kernel's backward must scale what it computed.
  const double upstream = 1.7;
  auto run = [&](bool kernel, torch::Tensor& b_grad, std::vector<torch::Tensor>& grads) {
    for (const auto& p : params) p.mutable_grad() = torch::Tensor();
    const torch::Tensor b = b0.clone().requires_grad_();
    const VAELoss l = kernel ? vae_loss_kernel(b, next, steps, eps, s, net->reward_decoder_weights(),
                                               net->obs_decoder_weights(), c.per_action)
                             : vae_loss_reference(*net, b, next, steps, eps, s);
    (l.total * upstream).backward();
    b_grad = b.grad();
    grads.clear();
    for (const auto& p : params) grads.push_back(p.grad().defined() ? p.grad().clone() : torch::zeros_like(p));
    return l;
  };
  torch::Tensor gb_ref, gb;
  std::vector<torch::Tensor> g_ref, g;
  const VAELoss ref = run(false, gb_ref, g_ref);
  const VAELoss got = run(true, gb, g);
  for (auto [a, e, what] :
       {std::tuple{got.total, ref.total, "total"}, std::tuple{got.reward_nll, ref.reward_nll, "reward"},
        std::tuple{got.obs_nll, ref.obs_nll, "obs"}, std::tuple{got.kl, ref.kl, "kl"}})
    EXPECT_NEAR(a.item<double>(), e.item<double>(), 1e-10) << what;
  ASSERT_TRUE(gb.defined());
  EXPECT_TRUE(torch::allclose(gb, gb_ref, 1e-9, 1e-10)) << "bottleneck\n" << gb << "\n" << gb_ref;
  for (size_t k = 0; k < params.size(); ++k)
    EXPECT_TRUE(torch::allclose(g[k], g_ref[k], 1e-9, 1e-10)) << "decoder parameter " << k;
}

TEST(VAEKernel, LossAndGradientsEqualTheReferenceUnderAutograd) {
  const std::vector<int> mixed{4, 1, 3, 0, 4};  // different lengths and an empty episode
  for (const char* task : {"tiger_s08", "bandit", "oracle", "cart", "dynbandit_sym"}) {
    expect_kernel_equals_reference({task, mixed});
    expect_kernel_equals_reference({task, {1, 1, 1}});         // T = 1
    expect_kernel_equals_reference({task, mixed, 0.0});        // no_kl: the KL logged, not trained
    expect_kernel_equals_reference({task, mixed, 0.5, 0.01});  // free bits below the KL: it passes
    expect_kernel_equals_reference({task, mixed, 0.5, 1e3});   // above: no KL gradient
    VAECase episode{task, mixed};
    episode.decode_episode = true;
    expect_kernel_equals_reference(episode);
    VAECase gauss{task, mixed};
    gauss.gaussian_std = 0.1;
    gauss.latent = 3;
    expect_kernel_equals_reference(gauss);
  }
  for (const char* task : {"tiger_s08", "bandit", "oracle"}) {  // discrete actions only
    VAECase per_action{task, {3, 2, 0, 3}};
    per_action.per_action = true;
    expect_kernel_equals_reference(per_action);
    per_action.decode_episode = true;
    expect_kernel_equals_reference(per_action);
  }
}

TEST(VAEKernel, NoStepsGiveAZeroLoss) {
  const TaskSpec spec = make_task("tiger_s08")->spec();
  PredictiveNet net = double_net(spec, {"tiger_s08", {}});
  const PackedSteps steps = pack_episodes(std::vector<int>{0, 0});
  const torch::Tensor b = torch::zeros({0, 4}, torch::kDouble).requires_grad_();
  const VAELoss l = vae_loss_kernel(b, torch::zeros({0, spec.input_dim()}, torch::kDouble), steps,
                                    torch::zeros({0, 2}, torch::kDouble), make_vae_settings(spec, 0.01, 1.0),
                                    net->reward_decoder_weights(), net->obs_decoder_weights(), false);
  EXPECT_EQ(l.total.item<double>(), 0.0);
  l.total.backward();
  EXPECT_EQ(b.grad().numel(), 0);
}

}  // namespace
}  // namespace metarl

namespace metarl {
namespace {

// ---- The policy head (policy_head_kernel.h) ----

TEST(PolicyHeadKernel, OutputsAndGradientsEqualTheLayersUnderAutograd) {
  for (auto [K, in, M, A] : {std::tuple{7, 5, 6, 3}, std::tuple{1, 4, 8, 2}, std::tuple{0, 3, 4, 2}}) {
    SCOPED_TRACE("K " + std::to_string(K));
    torch::manual_seed(3);
    torch::nn::Linear hidden(in, M), actor(M, A), critic(M, 1);
    for (auto* l : {&hidden, &actor, &critic}) (*l)->to(torch::kDouble);
    const torch::Tensor x0 = torch::randn({K, in}, torch::kDouble);
    const torch::Tensor g_logits = torch::randn({K, A}, torch::kDouble), g_values = torch::randn({K}, torch::kDouble);
    std::vector<torch::Tensor> params;
    for (auto* l : {&hidden, &actor, &critic})
      for (const auto& p : (*l)->parameters()) params.push_back(p);
    auto grads = [&](bool kernel, torch::Tensor& x_grad, torch::Tensor& logits, torch::Tensor& values) {
      for (const auto& p : params) p.mutable_grad() = torch::Tensor();
      const torch::Tensor x = x0.clone().requires_grad_();
      if (kernel) {
        const PolicyHeadOutput o = policy_head(x, policy_head_weights(hidden, actor, critic));
        logits = o.logits, values = o.values;
      } else {
        const torch::Tensor z = torch::tanh(hidden->forward(x));
        logits = actor->forward(z), values = critic->forward(z).squeeze(-1);
      }
      torch::autograd::backward({logits, values}, {g_logits, g_values});
      x_grad = x.grad();
      std::vector<torch::Tensor> g;
      for (const auto& p : params) g.push_back(p.grad().defined() ? p.grad().clone() : torch::zeros_like(p));
      return g;
    };
    torch::Tensor xg_ref, l_ref, v_ref, xg, l, v;
    const auto ref = grads(false, xg_ref, l_ref, v_ref);
    const auto got = grads(true, xg, l, v);
    EXPECT_TRUE(torch::allclose(l, l_ref, 1e-12, 1e-12));
    EXPECT_TRUE(torch::allclose(v, v_ref, 1e-12, 1e-12));
    EXPECT_EQ(v.sizes(), v_ref.sizes());
    EXPECT_TRUE(torch::allclose(xg, xg_ref, 1e-11, 1e-12));
    for (size_t k = 0; k < params.size(); ++k) EXPECT_TRUE(torch::allclose(got[k], ref[k], 1e-11, 1e-12)) << k;
  }
}

}  // namespace
}  // namespace metarl

namespace metarl {
namespace {

// ---- The whole update's gradients: every kind, both cells ----

// The update's pass as the trainer runs it (forward_packed: the packed recurrence, the policy
// head node, the VAE kernel) against the same network's padded forward through LibTorch's
// modules (torch's RNN/GRU, Linear layers) and the reference VAE loss, in double: the
// gradients of the policy loss (random gradients at the logits and values) plus the -ELBO.
void expect_update_gradients_equal(const std::string& kind, bool gru, const std::vector<int>& lengths) {
  SCOPED_TRACE(kind + (gru ? " gru" : " rnn") + " lengths " + std::to_string(lengths.size()));
  torch::manual_seed(21);
  const auto task = make_task("tiger_s08");
  const TaskSpec spec = task->spec();
  const RunConfig cfg = RunConfig::from_json({{"task", "tiger_s08"},
                                              {"agent",
                                               {{"kind", kind},
                                                {"rnn", gru ? "gru" : "rnn"},
                                                {"hidden_size", 7},
                                                {"bottleneck", 4},
                                                {"mlp_hidden", 5},
                                                {"decoder_hidden", 6}}}},
                                             "test");
  RecurrentAgent net = make_agent(cfg, spec);
  net->to(torch::kDouble);
  const bool predictive = kind != "rl2";
  const PackedSteps p = pack_episodes(lengths);
  const int64_t T = p.steps(), N = static_cast<int64_t>(lengths.size()), K = p.rows();
  const torch::Tensor inputs = torch::randn({T + 1, N, spec.input_dim()}, torch::kDouble);
  const torch::Tensor g_logits = torch::randn({K, spec.action.n}, torch::kDouble),
                      g_values = torch::randn({K}, torch::kDouble);
  const torch::Tensor eps = torch::randn({K, 2}, torch::kDouble);
  VAESettings s = make_vae_settings(spec, VAEOptions::from(cfg).kl_coef, VAEOptions::from(cfg).gaussian_std);
  const auto params = net->parameters();
  auto gradients = [&](bool fast) {
    for (const auto& q : params) q.mutable_grad() = torch::Tensor();
    torch::Tensor logits, values, bottleneck;
    if (fast) {
      const AgentOutput out = net->forward_packed(p.gather(inputs.narrow(0, 0, T)), p, {}, true);
      logits = out.logits, values = out.values, bottleneck = out.bottleneck;
    } else {
      const AgentOutput out = net->forward(inputs.narrow(0, 0, T), net->initial_state(N).to(torch::kDouble));
      logits = p.gather(out.logits), values = p.gather(out.values), bottleneck = p.gather(out.bottleneck);
    }
    torch::Tensor loss = (logits * g_logits).sum() + (values * g_values).sum();
    if (predictive) {
      auto& pred = dynamic_cast<PredictiveNetImpl&>(*net);
      const torch::Tensor next = p.gather(inputs, 1);
      loss = loss + (fast ? vae_loss(pred, bottleneck, next, p, eps, s)
                          : vae_loss_reference(pred, bottleneck, next, p, eps, s))
                        .total;
    }
    loss.backward();
    std::vector<torch::Tensor> g;
    for (const auto& q : params) g.push_back(q.grad().defined() ? q.grad().clone() : torch::zeros_like(q));
    return g;
  };
  const auto ref = gradients(false), got = gradients(true);
  double total = 0;
  for (size_t k = 0; k < params.size(); ++k) {
    EXPECT_TRUE(torch::allclose(got[k], ref[k], 1e-9, 1e-11)) << "parameter " << k << " " << params[k].sizes();
    total += ref[k].abs().sum().item<double>();
  }
  EXPECT_GT(total, 0.0);
}

TEST(UpdateGradients, EveryKindAndCellEqualLibTorchAutogradInDouble) {
  for (const char* kind : {"rl2", "predictive", "no_kl", "joint_rl"})
    for (bool gru : {false, true}) {
      expect_update_gradients_equal(kind, gru, {4, 1, 0, 3});  // different lengths, an empty episode
      expect_update_gradients_equal(kind, gru, {1, 1, 1});     // T = 1
    }
}

}  // namespace
}  // namespace metarl

namespace metarl {
namespace {

// ---- The products (blas/gemm.h): the small-product loops and the BLAS path agree ----

TEST(Gemm, SmallAndBlasProductsEqualTheReference) {
  torch::manual_seed(2);
  for (auto [m, n, k] : {std::tuple{3, 4, 2}, std::tuple{16, 8, 3}, std::tuple{40, 64, 30}, std::tuple{5, 7, 0},
                         std::tuple{200, 96, 64}})
    for (double beta : {0.0, 1.0, 0.5}) {
      SCOPED_TRACE(std::to_string(m) + "x" + std::to_string(n) + "x" + std::to_string(k) + " beta " +
                   std::to_string(beta));
      const auto d = torch::kDouble;
      const torch::Tensor a = torch::randn({m, k}, d), b = torch::randn({k, n}, d), bt = b.t().contiguous();
      const torch::Tensor at = a.t().contiguous(), c0 = torch::randn({m, n}, d);
      const torch::Tensor expected = torch::mm(a, b) + beta * c0;
      for (bool transposed : {false, true}) {
        torch::Tensor c = c0.clone();
        const torch::Tensor& w = transposed ? bt : b;
        gemm_rows<double>(m, n, k, a.data_ptr<double>(), k, w.data_ptr<double>(), transposed ? k : n, transposed, beta,
                          c.data_ptr<double>(), n);
        EXPECT_TRUE(torch::allclose(c, expected, 1e-12, 1e-12)) << "gemm_rows transposed " << transposed;
      }
      torch::Tensor c = c0.clone();
      gemm_at_b<double>(m, n, k, at.data_ptr<double>(), m, b.data_ptr<double>(), n, beta, c.data_ptr<double>(), n);
      EXPECT_TRUE(torch::allclose(c, expected, 1e-12, 1e-12)) << "gemm_at_b";
    }
  // beta 0 overwrites whatever C held, NaN included.
  torch::Tensor c = torch::full({2, 2}, std::numeric_limits<double>::quiet_NaN(), torch::kDouble);
  const torch::Tensor a = torch::ones({2, 1}, torch::kDouble), b = torch::ones({1, 2}, torch::kDouble);
  gemm_rows<double>(2, 2, 1, a.data_ptr<double>(), 1, b.data_ptr<double>(), 2, false, 0.0, c.data_ptr<double>(), 2);
  EXPECT_TRUE(torch::equal(c, torch::ones({2, 2}, torch::kDouble)));
}

}  // namespace
}  // namespace metarl

namespace metarl {
namespace {

// The reward one-hot of the update's float rows (row by row) against its tensor form.
TEST(RewardOneHotRows, EqualTheTensorForm) {
  const TaskSpec spec = make_task("oracle")->spec();
  const RewardOneHot onehot = reward_onehot_for(spec);
  torch::manual_seed(4);
  torch::Tensor x = torch::zeros({6, spec.input_dim()});
  for (int64_t k = 1; k < 6; ++k) {
    x[k][spec.obs_dim + (k % spec.action.input_width())] = 1.0F;  // an action taken
    x[k][spec.input_dim() - 1] = static_cast<float>(spec.reward_values[k % spec.reward_values.size()]) + 0.01F;
  }
  const torch::Tensor rows = onehot.encode(x), ops = onehot.encode(x.to(torch::kDouble)).to(torch::kFloat);
  EXPECT_TRUE(torch::equal(rows, ops));
  EXPECT_EQ(rows[0].narrow(0, spec.obs_dim + spec.action.input_width(), onehot.classes()).sum().item<float>(), 0.0F);
}

}  // namespace
}  // namespace metarl
