// The general path (an LSTM trunk: the network's own forward while acting and in the update)
// against the sequence forward, and an LSTM run of each kind trained end to end.
#include <gtest/gtest.h>

#include <fstream>
#include <sstream>

#include "agents/kinds/kind_registry.h"
#include "agents/policy/network_step.h"
#include "agents/recurrence/packed_steps.h"
#include "agents/trainer/evaluation.h"
#include "agents/trainer/trainer.h"
#include "core/error.h"
#include "envs/common/registry.h"

namespace metarl {
namespace fs = std::filesystem;
namespace {

RecurrentAgent lstm_net(const std::string& task_id, const std::string& kind) {
  const json user = {{"task", task_id}, {"agent", {{"kind", kind}, {"rnn", "lstm"}, {"hidden_size", 12}}}};
  return make_agent(RunConfig::from_json(user, "test"), make_task(task_id)->spec());
}

AgentStep::Matrix rows_of(const torch::Tensor& t) {  // [1, m, k] -> [m, k]
  const torch::Tensor c = t.reshape({-1, t.size(-1)}).contiguous();
  return Eigen::Map<const AgentStep::Matrix>(c.data_ptr<float>(), c.size(0), c.size(1));
}

// metrics.csv without its timing columns (wall_s, charts/sps), which differ between runs.
std::string metrics_without_timing(const fs::path& run) {
  std::ifstream in(run / "metrics.csv");
  std::string header, out;
  std::getline(in, header);
  std::vector<bool> timing;
  std::stringstream hs(header);
  for (std::string c; std::getline(hs, c, ',');) timing.push_back(c == "wall_s" || c == "charts/sps");
  for (std::string line; std::getline(in, line); out += "\n") {
    std::stringstream ls(line);
    size_t i = 0;
    for (std::string v; std::getline(ls, v, ','); ++i) out += (timing.at(i) ? std::string("-") : v) + ",";
  }
  return out;
}

}  // namespace

TEST(GeneralPath, AnLstmActsThroughItsForwardAndAGruThroughThePackedStep) {
  EXPECT_FALSE(lstm_net("tiger_s08", "rl2")->packed());
  EXPECT_EQ(lstm_net("tiger_s08", "rl2")->initial_state(3).sizes(), (std::vector<int64_t>{1, 3, 24}));  // h and c
  EXPECT_NE(dynamic_cast<NetworkStep*>(make_agent_step(lstm_net("tiger_s08", "predictive")).get()), nullptr);
  const json gru = {{"task", "tiger_s08"}, {"agent", {{"rnn", "gru"}}}};
  const RecurrentAgent packed = make_agent(RunConfig::from_json(gru, "test"), make_task("tiger_s08")->spec());
  EXPECT_TRUE(packed->packed());
  EXPECT_NE(dynamic_cast<ActingStep*>(make_agent_step(packed).get()), nullptr);
  EXPECT_THROW(lstm_net("tiger_s08", "rl2")->acting_weights(), Error);
}

TEST(GeneralPath, StepByStepActingEqualsTheSequenceForward) {
  for (const char* kind : {"rl2", "predictive"})
    for (const char* task : {"tiger_s08", "cart"}) {
      SCOPED_TRACE(std::string(kind) + " " + task);
      const RecurrentAgent net = lstm_net(task, kind);
      torch::manual_seed(5);
      const int64_t T = 4, N = 3, D = make_task(task)->spec().input_dim();
      const torch::Tensor x = torch::randn({T, N, D});
      torch::NoGradGuard no_grad;
      const AgentOutput ref = net->forward(x, net->initial_state(N));
      const std::unique_ptr<AgentStep> step = make_agent_step(net);
      AgentStep::Matrix h = rows_of(net->initial_state(N));
      for (int64_t t = 0; t < T; ++t) {
        const AgentStep::Matrix& out = (*step)(rows_of(x[t]), h);
        EXPECT_LT((out - rows_of(ref.logits[t])).cwiseAbs().maxCoeff(), 1e-5F) << "step " << t;
      }
      EXPECT_LT((h - rows_of(ref.h_last)).cwiseAbs().maxCoeff(), 1e-5F);
    }
}

TEST(GeneralPath, ThePackedUpdateEqualsTheSequenceForwardOnTheLiveSteps) {
  for (const char* kind : {"rl2", "predictive", "joint_rl"}) {
    SCOPED_TRACE(kind);
    const RecurrentAgent net = lstm_net("tiger_s08", kind);
    torch::manual_seed(7);
    const std::vector<int> lengths = {5, 2, 5, 1, 3};
    const int64_t T = 5, N = 5, D = make_task("tiger_s08")->spec().input_dim();
    const torch::Tensor x = torch::randn({T, N, D});
    const PackedSteps p = pack_episodes(lengths);
    const AgentOutput ref = net->forward(x, net->initial_state(N));
    const AgentOutput out = net->forward_packed(p.gather(x), p, torch::Tensor());
    EXPECT_LT((out.logits - p.gather(ref.logits)).abs().max().item<float>(), 1e-5F);
    EXPECT_LT((out.values - p.gather(ref.values)).abs().max().item<float>(), 1e-5F);
    EXPECT_LT((out.bottleneck - p.gather(ref.bottleneck)).abs().max().item<float>(), 1e-5F);
    // The gradient reaches the LSTM's weights through the packed pass (RL², joint_rl: the policy's).
    net->zero_grad();
    (out.values.sum() + out.bottleneck.pow(2).sum()).backward();
    const auto named = net->named_parameters();
    EXPECT_GT(named["rnn.weight_hh_l0"].grad().abs().sum().item<float>(), 0.0F);
  }
}

TEST(GeneralPath, LstmRunsOfBothKindsTrainReproduciblyAndEvaluate) {
  for (const char* kind : {"rl2", "predictive"}) {
    SCOPED_TRACE(kind);
    const json user = {{"task", "tiger_s08"},
                       {"agent", {{"kind", kind}, {"rnn", "lstm"}, {"hidden_size", 16}}},
                       {"train", {{"updates", 40}, {"num_envs", 8}, {"log_interval", 10}, {"checkpoint_interval", 20}}},
                       {"eval", {{"episodes", 200}, {"num_envs", 50}}}};
    const RunConfig config = RunConfig::from_json(user, "test");
    std::vector<std::string> metrics;
    for (int run = 0; run < 2; ++run) {
      const fs::path dir =
          fs::temp_directory_path() / ("metarl_lstm_" + std::to_string(::getpid()) + kind + std::to_string(run));
      fs::remove_all(dir);
      train(config, dir);
      metrics.push_back(metrics_without_timing(dir));
      EvalRequest request;
      request.run_dir = dir;
      const json result = run_evaluation(request);
      EXPECT_TRUE(std::isfinite(result["return_mean"].get<double>()));
      fs::remove_all(dir);
    }
    EXPECT_EQ(metrics[0], metrics[1]);
  }
}

}  // namespace metarl
