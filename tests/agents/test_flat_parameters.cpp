// Packing parameters into one buffer changes where they live, not what training computes.
#include <gtest/gtest.h>

#include <filesystem>
#include <limits>

#include "agents/rl2/rl2.h"
#include "agents/trainer/flat_adam.h"
#include "agents/trainer/flat_parameters.h"

namespace metarl {
namespace {

RL2Net small_net(bool gru) {
  torch::manual_seed(4);
  RL2Options o;
  o.input_dim = 6;
  o.num_actions = 3;
  o.hidden_size = 8;
  o.cell = gru ? Cell::Gru : Cell::Rnn;
  return RL2Net(o);
}

torch::Tensor objective(RL2Net& net, const torch::Tensor& x) {
  const AgentOutput out = net->forward(x, net->initial_state(x.size(1)));
  return out.logits.pow(2).mean() + out.values.mean();
}

TEST(FlatParameters, SameOutputsGradientsAndAdamStepsAsSeparateTensors) {
  for (bool gru : {false, true}) {
    RL2Net a = small_net(gru), b = small_net(gru);
    const torch::Tensor x = torch::randn({5, 3, 6});
    FlatParameters flat(b->parameters());
    int64_t total = 0;
    for (const auto& p : a->parameters()) total += p.numel();
    ASSERT_EQ(flat.numel(), total);
    torch::optim::Adam opt_a(a->parameters(), torch::optim::AdamOptions(1e-2));
    torch::optim::Adam opt_b(flat.as_list(), torch::optim::AdamOptions(1e-2));
    for (int step = 0; step < 3; ++step) {
      opt_a.zero_grad();
      opt_b.zero_grad();
      const torch::Tensor la = objective(a, x), lb = objective(b, x);
      EXPECT_EQ(la.item<float>(), lb.item<float>());
      la.backward();
      lb.backward();
      // The gradients landed in the flat buffer, in parameter order. Equal to rounding, not bit
      // for bit: OpenBLAS's AVX-512 kernels round differently with the operands' alignment,
      // which packing changes (seen on a SkylakeX machine: a few ulp in the GRU's gradients).
      std::vector<torch::Tensor> grads;
      for (const auto& p : a->parameters()) grads.push_back(p.grad().reshape(-1));
      const torch::Tensor ga = torch::cat(grads), gb = flat.tensor().grad();
      EXPECT_TRUE(torch::allclose(ga, gb, 1e-5, 1e-7)) << (ga - gb).abs().max().item<double>();
      const double na = torch::nn::utils::clip_grad_norm_(a->parameters(), 0.1);
      const double nb = torch::nn::utils::clip_grad_norm_(flat.as_list(), 0.1);
      EXPECT_NEAR(na, nb, 1e-6 * na);
      opt_a.step();
      opt_b.step();
      const auto pa = a->parameters(), pb = b->parameters();
      for (size_t i = 0; i < pa.size(); ++i) EXPECT_TRUE(torch::allclose(pa[i], pb[i], 1e-6, 1e-7)) << i;
    }
  }
}

TEST(FlatParameters, RepackAfterLoadKeepsTheLoadedValuesAndTrainsThem) {
  RL2Net a = small_net(false), b = small_net(false);
  {
    torch::NoGradGuard no_grad;
    for (auto& p : a->parameters()) p.add_(1.0);
  }
  const auto path = std::filesystem::temp_directory_path() / ("metarl_flat_" + std::to_string(::getpid()) + ".pt");
  torch::save(a, path.string());
  FlatParameters flat(b->parameters());
  torch::load(b, path.string());  // re-points b's parameters to the loaded storage
  std::filesystem::remove(path);
  flat.repack();
  const auto pa = a->parameters(), pb = b->parameters();
  std::vector<torch::Tensor> values;
  for (size_t i = 0; i < pa.size(); ++i) {
    EXPECT_TRUE(torch::equal(pa[i], pb[i]));
    values.push_back(pb[i].reshape(-1));
  }
  EXPECT_TRUE(torch::equal(torch::cat(values), flat.tensor()));
  // A step on the flat tensor moves the module's parameters.
  torch::optim::SGD sgd(flat.as_list(), torch::optim::SGDOptions(0.5));
  sgd.zero_grad();
  objective(b, torch::randn({4, 2, 6})).backward();
  sgd.step();
  EXPECT_FALSE(torch::equal(b->parameters()[0], a->parameters()[0]));
}

// The single-pass clip and Adam step against torch's clip_grad_norm_ and Adam::step on the
// same flat parameter, over steps that clip and steps that do not, with an annealed rate:
// equal to float rounding (the norm is summed in double there, in float lanes here).
TEST(FlatAdam, ClipAndStepEqualTorchsToFloatRounding) {
  torch::manual_seed(9);
  std::vector<torch::Tensor> pa{torch::randn({40, 3}), torch::randn({7})}, pb{pa[0].clone(), pa[1].clone()};
  FlatParameters a(pa), b(pb);
  torch::optim::Adam opt_a(a.as_list(), torch::optim::AdamOptions(3e-3).eps(1e-6));
  torch::optim::Adam opt_b(b.as_list(), torch::optim::AdamOptions(3e-3).eps(1e-6));
  for (int step = 0; step < 6; ++step) {
    const torch::Tensor g = torch::randn({a.numel()}) * (step % 2 ? 10.0 : 0.01);
    a.tensor().mutable_grad().copy_(g);
    b.tensor().mutable_grad().copy_(g);
    const double max_norm = step == 4 ? std::numeric_limits<double>::infinity() : 1.0;
    const double na = torch::nn::utils::clip_grad_norm_(a.as_list(), max_norm);
    const double nb = clip_flat_gradient(b, max_norm);
    EXPECT_NEAR(na, nb, 1e-6 * na) << step;
    EXPECT_TRUE(torch::allclose(a.tensor().grad(), b.tensor().grad(), 1e-6, 1e-9)) << step;
    for (auto* o : {&opt_a, &opt_b})
      static_cast<torch::optim::AdamOptions&>(o->param_groups()[0].options()).lr(3e-3 / (1 + step));
    opt_a.step();
    const int64_t version = b.tensor()._version();
    adam_step_flat(opt_b, b);
    EXPECT_GT(b.tensor()._version(), version) << "the step must move the version counter";
    EXPECT_TRUE(torch::allclose(a.tensor(), b.tensor(), 1e-6, 1e-8)) << step;
    const auto& sa = static_cast<torch::optim::AdamParamState&>(*opt_a.state().begin()->second);
    const auto& sb = static_cast<torch::optim::AdamParamState&>(*opt_b.state().begin()->second);
    EXPECT_EQ(sa.step(), sb.step());
    EXPECT_TRUE(torch::allclose(sa.exp_avg_sq(), sb.exp_avg_sq(), 1e-6, 1e-12));
  }
  // The views are still the parameters: the step moved them.
  EXPECT_TRUE(torch::allclose(pb[1], b.tensor().narrow(0, 120, 7)));
}

}  // namespace
}  // namespace metarl
