// The Eigen acting step against the network's own forward (T = 1): the same logits and next
// state for every agent kind and cell, discrete and Gaussian policies, including weights
// packed into FlatParameters and changed by an optimizer step after the step was built.
#include <gtest/gtest.h>

#include <cstring>

#include "agents/policy/acting_step.h"
#include "agents/recurrence/packed_steps.h"
#include "agents/trainer/flat_parameters.h"
#include "agents/trainer/trainer.h"
#include "core/error.h"
#include "envs/common/registry.h"

namespace metarl {

namespace {

ActingStep::Matrix to_matrix(const torch::Tensor& t) {  // [1, m, k] or [m, k]
  const torch::Tensor c = t.reshape({-1, t.size(-1)}).contiguous();
  return Eigen::Map<const ActingStep::Matrix>(c.data_ptr<float>(), c.size(0), c.size(1));
}

void expect_step_matches_forward(const std::string& task_id, const std::string& kind, bool gru,
                                 json agent = json::object()) {
  SCOPED_TRACE(task_id + " " + kind + (gru ? " gru " : " rnn ") + agent.dump());
  const auto task = make_task(task_id);
  json user = {{"task", task_id}, {"agent", {{"kind", kind}, {"hidden_size", 24}, {"bottleneck", 4}}}};
  user["agent"].merge_patch(agent);
  RunConfig config = RunConfig::from_json(user, "test");
  config.cell = gru ? "gru" : "rnn";
  RecurrentAgent net = make_agent(config, task->spec());
  FlatParameters flat(net->parameters());
  ActingStep step(net->acting_weights());
  // An optimizer step after the acting step was built: it must see the new weights.
  torch::optim::SGD sgd(flat.as_list(), 0.1);
  for (auto& p : flat.as_list()) p.mutable_grad() = torch::randn_like(p);
  sgd.step();

  torch::manual_seed(11);
  const int64_t m = 5, D = task->spec().input_dim();
  torch::Tensor h = 0.5 * torch::randn({1, m, 24});
  ActingStep::Matrix h_eigen = to_matrix(h);
  for (int t = 0; t < 4; ++t) {
    const torch::Tensor x = torch::randn({1, m, D});
    const ActingStep::Matrix x_eigen = to_matrix(x);
    const ActingStep::Matrix& out = step(x_eigen, h_eigen);
    torch::NoGradGuard no_grad;
    const AgentOutput ref = net->forward(x, h);
    h = ref.h_last;
    EXPECT_TRUE(out.isApprox(to_matrix(ref.logits), 1e-5F)) << "step " << t;
    EXPECT_LT((out - to_matrix(ref.logits)).cwiseAbs().maxCoeff(), 1e-5F);
    EXPECT_LT((h_eigen - to_matrix(ref.h_last)).cwiseAbs().maxCoeff(), 1e-5F);
  }
}

}  // namespace

TEST(ActingStep, MatchesForwardForEveryAgentAndCell) {
  for (const std::string kind : {"rl2", "predictive", "joint_rl"})
    for (const bool gru : {false, true}) {
      expect_step_matches_forward("tiger_s08", kind, gru);
      expect_step_matches_forward("cart", kind, gru);
      for (const json& agent : {json{{"embed_dim", 0}, {"init", "torch"}}, json{{"embed_dim", 5}}})
        for (const char* task : {"tiger_s08", "bandit", "cart"}) expect_step_matches_forward(task, kind, gru, agent);
    }
  // The reward read as a one-hot of the task's reward values, with and without embeddings.
  for (const std::string kind : {"rl2", "predictive"})
    for (const bool gru : {false, true})
      for (const char* task : {"tiger_s08", "bandit", "oracle"})
        for (const int embed : {0, 5})
          expect_step_matches_forward(task, kind, gru, {{"reward_input", "onehot"}, {"embed_dim", embed}});
  // The predictive policy that also reads o_t.
  for (const bool gru : {false, true})
    for (const char* task : {"tiger_s08", "cart"})
      expect_step_matches_forward(task, "predictive", gru, {{"policy_obs", true}, {"embed_dim", 3}});
}

TEST(ActingStep, RejectsMismatchedWeights) {
  const auto task = make_task("tiger_s08");
  RunConfig config = RunConfig::from_json({{"task", "tiger_s08"}, {"agent", {{"kind", "rl2"}}}}, "test");
  ActingWeights w = make_agent(config, task->spec())->acting_weights();
  w.gru = true;  // tanh-RNN weights read as a GRU's
  EXPECT_THROW(ActingStep{w}, Error);
  w.gru = false;
  w.w_actor = w.w_actor.t();  // not contiguous
  EXPECT_THROW(ActingStep{w}, Error);
}

}  // namespace metarl

namespace metarl {
namespace {

// The update's packed pass (forward_packed) from the states the acting step computed, and
// from states it computes itself, against the network's forward over the padded batch:
// outputs within the acting step's 1e-5, and the same parameter gradients.
void expect_packed_update_matches_forward(const std::string& task_id, const std::string& kind, bool gru) {
  SCOPED_TRACE(task_id + " " + kind + (gru ? " gru" : " rnn"));
  const auto task = make_task(task_id);
  RunConfig config = RunConfig::from_json(
      {{"task", task_id}, {"agent", {{"kind", kind}, {"hidden_size", 24}, {"bottleneck", 4}}}}, "test");
  config.cell = gru ? "gru" : "rnn";
  RecurrentAgent net = make_agent(config, task->spec());
  torch::manual_seed(3);
  const std::vector<int> lengths = {5, 2, 5, 1, 3};
  const int64_t T = 5, N = 5, D = task->spec().input_dim();
  const torch::Tensor x = torch::randn({T, N, D});
  // The acting step over every row (rows past an episode's end are never read).
  ActingStep step(net->acting_weights());
  torch::Tensor states = torch::zeros({T, N, 24});
  ActingStep::Matrix h = ActingStep::Matrix::Zero(N, 24);
  for (int64_t t = 0; t < T; ++t) {
    step(to_matrix(x[t]), h);
    std::memcpy(states[t].data_ptr<float>(), h.data(), sizeof(float) * N * 24);
  }
  const PackedSteps p = pack_episodes(lengths);
  const torch::Tensor xp = p.gather(x);
  const AgentOutput ref = net->forward(x, net->initial_state(N));
  const torch::Tensor R = torch::randn({T, N, ref.logits.size(2)}), V = torch::randn({T, N});
  const auto loss_of = [&](const AgentOutput& o, bool packed) {
    const torch::Tensor r = packed ? p.gather(R) : R, v = packed ? p.gather(V) : V;
    torch::Tensor l = (o.logits * r).sum() + (o.values * v).sum() + o.bottleneck.pow(2).sum();
    if (packed) return l;
    const torch::Tensor live = p.scatter(torch::ones({p.rows()}));  // masks the padded rows out
    return (o.logits * r * live.unsqueeze(-1)).sum() + (o.values * v * live).sum() +
           (o.bottleneck.pow(2) * live.unsqueeze(-1)).sum();
  };
  std::vector<torch::Tensor> grads_ref;
  net->zero_grad();
  loss_of(ref, false).backward();
  for (const auto& q : net->parameters()) grads_ref.push_back(q.grad().defined() ? q.grad().clone() : torch::Tensor());
  for (const bool from_acting : {true, false}) {
    SCOPED_TRACE(from_acting ? "states from the acting step" : "states computed");
    net->zero_grad();
    const AgentOutput out = net->forward_packed(xp, p, from_acting ? p.gather(states) : torch::Tensor());
    EXPECT_LT((out.logits - p.gather(ref.logits)).abs().max().item<float>(), 1e-5F);
    EXPECT_LT((out.values - p.gather(ref.values)).abs().max().item<float>(), 1e-5F);
    EXPECT_LT((out.bottleneck - p.gather(ref.bottleneck)).abs().max().item<float>(), 1e-5F);
    loss_of(out, true).backward();
    const auto params = net->parameters();
    for (size_t k = 0; k < params.size(); ++k) {
      ASSERT_EQ(params[k].grad().defined(), grads_ref[k].defined()) << "parameter " << k;
      if (grads_ref[k].defined()) {
        EXPECT_TRUE(torch::allclose(params[k].grad(), grads_ref[k], 1e-4, 1e-5)) << "parameter " << k;
      }
    }
  }
}

}  // namespace

TEST(ActingStep, PackedUpdateFromItsStatesMatchesTheForward) {
  for (const std::string kind : {"rl2", "predictive", "joint_rl"})
    for (const bool gru : {false, true})
      for (const char* task : {"tiger_s08", "bandit"}) expect_packed_update_matches_forward(task, kind, gru);
}

}  // namespace metarl
