// State machine simulation against machines whose answers are known (method §4): an invertible
// affine map of the Bayes belief, independent noise, a verbose copy of the history, and the
// Bayes agent itself; D_o by hand on a two-step Tiger episode; the reference data's
// alignment; and the meta-RL agent's teacher forcing and readouts.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "agents/trainer/checkpoint.h"
#include "agents/trainer/run_config.h"
#include "agents/trainer/trainer.h"
#include "core/error.h"
#include "envs/common/registry.h"
#include "sms/agent_states.h"
#include "sms/analyse.h"
#include "sms/mapper.h"
#include "sms/simulation.h"

namespace metarl {
namespace {

struct Reference {
  std::shared_ptr<const Task> task;
  std::shared_ptr<BayesSolver> solver;
  ReferenceSet train, test;
};

const Reference& reference(const std::string& id) {
  static std::map<std::string, Reference> cache;
  auto it = cache.find(id);
  if (it != cache.end()) return it->second;
  Reference r;
  r.task = make_task(id);
  auto solvers = r.task->make_solvers();
  r.solver = std::move(solvers.front());
  r.solver->solve();
  r.train = collect_reference(*r.task, r.solver, 300, 11, "sms_train");
  r.test = collect_reference(*r.task, r.solver, 200, 11, "sms_test");
  return cache.emplace(id, std::move(r)).first->second;
}

SimulationSettings settings(uint64_t seed = 3) {
  SimulationSettings s;
  s.mapper.seed = seed;
  return s;
}

MachineView bayes_view(const Reference& r) { return bayes_machine_view(*r.solver, r.train, r.test); }

double reward_range(const TaskSpec& spec) { return spec.reward_max - spec.reward_min; }

TEST(Reference, RowsAreAlignedWithTheBayesAgentsSteps) {
  const Reference& r = reference("tiger_s08");
  const ReferenceSet& ref = r.test;
  ASSERT_EQ(ref.episodes(), 200);
  ASSERT_EQ(static_cast<int>(ref.envs.size()), ref.steps());
  bool some_episode_ended_early = false;
  for (int e = 0; e < ref.episodes(); ++e) {
    const int start = ref.episode_start[e], len = ref.length(e);
    ASSERT_GE(len, 1);
    ASSERT_LE(len, ref.spec.horizon);
    some_episode_ended_early |= len < ref.spec.horizon;
    // Row t: steps-to-go T - t, the input (o_0, 0, 0) at t = 0, the belief before a_t.
    for (int t = 0; t < len; ++t) EXPECT_EQ(ref.steps_to_go[start + t], ref.spec.horizon - t);
    EXPECT_EQ(ref.inputs.row(start).tail(ref.spec.input_dim() - ref.spec.obs_dim).cwiseAbs().sum(), 0.0F);
    EXPECT_DOUBLE_EQ(ref.bayes_states(start, 0), 0.5);  // P(tiger left) before any evidence
    // Row t + 1's input holds a_t: the action the Bayes agent chose at row t.
    for (int t = 0; t + 1 < len; ++t) {
      Eigen::Index a = 0;
      ref.inputs.row(start + t + 1).segment(ref.spec.obs_dim, ref.spec.action.n).maxCoeff(&a);
      EXPECT_EQ(a, ref.bayes_actions.index[start + t]);
    }
  }
  EXPECT_TRUE(some_episode_ended_early) << "Tiger episodes end when a door is opened";
  // The readout of the Bayes machine's own states is what it did.
  EXPECT_EQ(bayes_readout(*r.solver, ref.bayes_states.cast<float>(), ref).index, ref.bayes_actions.index);
}

TEST(Dissimilarity, OutputDissimilarityByHandOnATwoStepTigerEpisode) {
  const auto task = make_task("tiger_s08");
  ReferenceSet ref;
  ref.spec = task->spec();
  Rng rng(1, "hand", 0);
  std::vector<float> obs(2);
  auto env = task->make_env();
  env->reset(rng, obs.data());
  ref.envs = {env->clone(), env->clone()};
  ref.inputs = Eigen::MatrixXf::Zero(2, ref.spec.input_dim());
  ref.episode_start = {0, 2};
  const bool tiger_left = env->hidden_state()(0) == 1.0;
  // Actions: 0 open-left, 1 open-right, 2 listen. Target: listen, open the treasure door;
  // mapped: open-left, then the same as the target.
  const int treasure = tiger_left ? 1 : 0;
  MachineActions target{{2, treasure}, {}}, mapped{{0, treasure}, {}};
  const OutputDissimilarity d = output_dissimilarity(ref, target, mapped);
  // |E[r | listen] - E[r | open-left]|: tiger left, |-1 - (-100)| = 99; right, |-1 - 10| = 11.
  EXPECT_DOUBLE_EQ(d.D_o, (tiger_left ? 99.0 : 11.0) / 2);
  EXPECT_DOUBLE_EQ(d.disagreement, 0.5);
  EXPECT_DOUBLE_EQ(output_dissimilarity(ref, target, target).D_o, 0.0);
}

TEST(Dissimilarity, StateDissimilarityIsNormalizedByTheTargetsSpread) {
  Eigen::MatrixXf y(4, 2), mean(4, 2);
  y << 0, 1, 2, 3, 4, 5, 6, 7;
  mean.rowwise() = y.colwise().mean();
  EXPECT_NEAR(state_dissimilarity(mean, y).normalized, 1.0, 1e-12);
  EXPECT_EQ(state_dissimilarity(y, y).normalized, 0.0);
  const Eigen::MatrixXf off = y.array() + 1.0F;
  // Every entry off by 1: squared error 8 against a spread of 2 * (9 + 1 + 1 + 9) = 40.
  EXPECT_NEAR(state_dissimilarity(off, y).normalized, 8.0 / 40.0, 1e-12);
  EXPECT_NEAR(state_dissimilarity(off, y).mse, 1.0, 1e-12);
}

TEST(Simulation, InvertibleAffineMapOfTheBeliefSimulatesBothWays) {
  const Reference& r = reference("tiger_s08");
  Eigen::Matrix2f a;
  a << 2.0F, 0.5F, -1.0F, 1.5F;
  const Eigen::RowVector2f c(3.0F, -1.0F);
  const Eigen::Matrix2f inverse = a.inverse();
  auto affine = [&](const Eigen::MatrixXd& s) -> Eigen::MatrixXf { return (s.cast<float>() * a).rowwise() + c; };
  const MachineView machine{"affine", affine(r.train.bayes_states), affine(r.test.bayes_states),
                            [&](const Eigen::MatrixXf& s) {
                              const Eigen::MatrixXf back = (s.rowwise() - c) * inverse;
                              return bayes_readout(*r.solver, back, r.test);
                            }};
  const MachineView bayes = bayes_view(r);
  const DirectionResult to_bayes = simulate(machine, bayes, r.train, r.test, settings());
  const DirectionResult from_bayes = simulate(bayes, machine, r.train, r.test, settings());
  EXPECT_LT(to_bayes.state.normalized, 0.02);
  EXPECT_LT(from_bayes.state.normalized, 0.02);
  EXPECT_LT(to_bayes.output.D_o, 0.01 * reward_range(r.task->spec()));
  EXPECT_LT(from_bayes.output.D_o, 0.01 * reward_range(r.task->spec()));
}

TEST(Simulation, IndependentNoiseDoesNotSimulate) {
  const Reference& r = reference("tiger_s08");
  Rng rng(7, "noise", 0);
  auto noise = [&](int rows) {
    Eigen::MatrixXf m(rows, 6);
    for (Eigen::Index i = 0; i < m.size(); ++i) m.data()[i] = static_cast<float>(rng.normal());
    return m;
  };
  const MachineView machine{"noise", noise(r.train.steps()), noise(r.test.steps()), [](const Eigen::MatrixXf& s) {
                              MachineActions out;
                              for (Eigen::Index i = 0; i < s.rows(); ++i) {
                                Eigen::Index k = 0;
                                s.row(i).head(3).maxCoeff(&k);
                                out.index.push_back(static_cast<int>(k));
                              }
                              return out;
                            }};
  const DirectionResult to_bayes = simulate(machine, bayes_view(r), r.train, r.test, settings());
  EXPECT_GE(to_bayes.state.normalized, 0.9);
  // Clearly above the bound the affine machine meets (1% of the reward range).
  EXPECT_GT(to_bayes.output.D_o, 0.01 * reward_range(r.task->spec()));
}

// A machine whose state is the whole history so far, (x_0, ..., x_t) zero-padded to the
// horizon. Its readout decodes the history and replays the Bayes filter on it.
MachineView verbose_machine(const Reference& r) {
  const TaskSpec& spec = r.task->spec();
  const int d = spec.input_dim();
  auto states = [&, d](const ReferenceSet& ref) {
    Eigen::MatrixXf m = Eigen::MatrixXf::Zero(ref.steps(), static_cast<Eigen::Index>(spec.horizon) * d);
    for (int e = 0; e < ref.episodes(); ++e)
      for (int t = 0; t < ref.length(e); ++t)
        for (int k = 0; k <= t; ++k)
          m.row(ref.episode_start[e] + t).segment(k * d, d) = ref.inputs.row(ref.episode_start[e] + k);
    return m;
  };
  return {"verbose", states(r.train), states(r.test), [&r, d](const Eigen::MatrixXf& s) {
            const TaskSpec& spec = r.task->spec();
            MachineActions out;
            std::vector<float> obs(spec.obs_dim);
            for (Eigen::Index i = 0; i < s.rows(); ++i) {
              auto filter = r.solver->make_filter();
              filter->reset();
              const int t_now = spec.horizon - r.test.steps_to_go[i];
              for (int k = 1; k <= t_now; ++k) {
                const Eigen::VectorXf x = s.row(i).segment(k * d, d).transpose();
                Eigen::Index a = 0;
                x.segment(spec.obs_dim, spec.action.n).maxCoeff(&a);
                Eigen::Index o = 0;
                const float best = x.head(spec.obs_dim).maxCoeff(&o);
                for (int j = 0; j < spec.obs_dim; ++j) obs[j] = best > 0.5F && j == o ? 1.0F : 0.0F;
                double reward = spec.reward_values.front();
                for (double v : spec.reward_values)
                  if (std::abs(v - x(d - 1)) < std::abs(reward - x(d - 1))) reward = v;
                filter->update(Action{static_cast<int>(a), nullptr}, obs.data(), reward);
              }
              out.index.push_back(r.solver->act(filter->belief(), r.test.steps_to_go[i]));
            }
            return out;
          }};
}

TEST(Simulation, VerboseHistorySimulatesTheBayesMachineOnlyOneWay) {
  const Reference& r = reference("tiger_d07");
  const MachineView machine = verbose_machine(r), bayes = bayes_view(r);
  // Its own readout reproduces the Bayes agent.
  EXPECT_EQ(machine.test_readout(machine.test_states).index, r.test.bayes_actions.index);
  const DirectionResult to_bayes = simulate(machine, bayes, r.train, r.test, settings());
  const DirectionResult from_bayes = simulate(bayes, machine, r.train, r.test, settings());
  // The history determines the belief; the belief does not determine the history.
  std::printf("verbose -> Bayes D_s %.4f D_o %.3f | Bayes -> verbose D_s %.4f\n", to_bayes.state.normalized,
              to_bayes.output.D_o, from_bayes.state.normalized);
  EXPECT_LT(to_bayes.state.normalized, 0.1);
  EXPECT_LT(to_bayes.output.D_o, 0.01 * reward_range(r.task->spec()));
  EXPECT_GT(from_bayes.state.normalized, 0.2);
  EXPECT_GT(from_bayes.state.normalized, 5 * to_bayes.state.normalized);
}

TEST(Simulation, BayesMachineSimulatesItself) {
  for (const std::string id : {"tiger_s08", "bandit"}) {
    const Reference& r = reference(id);
    const MachineView bayes = bayes_view(r);
    const DirectionResult d = simulate(bayes, bayes, r.train, r.test, settings());
    EXPECT_LT(d.state.normalized, 0.01) << id;
    EXPECT_LT(d.output.D_o, 0.005 * reward_range(r.task->spec())) << id;
  }
}

// analysis.bayes_state: a clock (the steps-to-go and nothing else) is simulated from the
// Bayes state that holds the steps-to-go, and not from the belief alone (the authors' Bayes
// state), whose machine still reads itself out exactly (its readout takes the steps-to-go
// from the reference).
TEST(Simulation, ABayesStateWithoutTheStepsToGoCannotSimulateAClock) {
  const Reference& r = reference("tiger_d07");
  const MachineView with = bayes_view(r), without = bayes_machine_view(*r.solver, r.train, r.test, false);
  ASSERT_EQ(without.test_states.cols(), r.test.belief_dim());
  EXPECT_EQ(without.test_readout(without.test_states).index, r.test.bayes_actions.index);
  auto clock = [](const ReferenceSet& ref) {
    Eigen::MatrixXf m(ref.steps(), 1);
    for (int i = 0; i < ref.steps(); ++i) m(i, 0) = static_cast<float>(ref.steps_to_go[i]);
    return m;
  };
  const MachineView machine{"clock", clock(r.train), clock(r.test), [&r](const Eigen::MatrixXf& s) {
                              return MachineActions{std::vector<int>(s.rows(), r.test.bayes_actions.index[0]), {}};
                            }};
  const double from_with = simulate(with, machine, r.train, r.test, settings()).state.normalized;
  const double from_without = simulate(without, machine, r.train, r.test, settings()).state.normalized;
  std::printf("Bayes -> clock D_s: with the steps-to-go %.4f, belief alone %.4f\n", from_with, from_without);
  EXPECT_LT(from_with, 0.02);
  EXPECT_GT(from_without, 0.5);
  const DirectionResult self = simulate(without, without, r.train, r.test, settings());
  EXPECT_LT(self.state.normalized, 0.01);
  EXPECT_LT(self.output.D_o, 0.005 * reward_range(r.task->spec()));
}

TEST(AgentStates, TeacherForcingAndReadoutsAgreeWithTheAgentsOwnForward) {
  const Reference& r = reference("tiger_s08");
  // The last: a predictive policy that reads o_t beside b_t, whose readout gets each step's o_t.
  for (const std::string variant : {"rl2", "predictive", "predictive+policy_obs"}) {
    const std::string kind = variant.substr(0, variant.find('+'));
    json agent = {{"kind", kind}, {"hidden_size", 16}, {"bottleneck", 4}};
    if (variant != kind) agent["policy_obs"] = true;
    const RunConfig config = RunConfig::from_json({{"task", "tiger_s08"}, {"agent", agent}}, "test");
    RecurrentAgent net = make_agent(config, r.task->spec());
    const AgentStates s = teacher_force(*net, r.test, /*batch_episodes=*/7);
    ASSERT_EQ(s.bottleneck.rows(), r.test.steps());
    ASSERT_EQ(s.recurrent.cols(), 16);
    // Either layer's readout of the agent's own states is the agent's own policy output.
    for (AgentLayer layer : {AgentLayer::Bottleneck, AgentLayer::Recurrent})
      EXPECT_LT((agent_policy_from(*net, layer, s.layer(layer), r.test.inputs) - s.policy).cwiseAbs().maxCoeff(), 1e-5)
          << kind << " " << layer_name(layer);
    // ... and that readout does read each step's o_t (other observations: another output).
    const Eigen::MatrixXf silent = Eigen::MatrixXf::Zero(r.test.steps(), r.test.inputs.cols());
    const float moved = (agent_policy_from(*net, AgentLayer::Bottleneck, s.bottleneck, silent) -
                         agent_policy_from(*net, AgentLayer::Bottleneck, s.bottleneck, r.test.inputs))
                            .cwiseAbs()
                            .maxCoeff();
    if (variant == kind)
      EXPECT_EQ(moved, 0.0F) << variant;
    else
      EXPECT_GT(moved, 1e-4F) << variant;
    // Episode 3 stepped one input at a time, carrying the hidden state.
    torch::NoGradGuard no_grad;
    torch::Tensor h = net->initial_state(1);
    const int e = 3, start = r.test.episode_start[e];
    for (int t = 0; t < r.test.length(e); ++t) {
      Eigen::RowVectorXf x = r.test.inputs.row(start + t);
      const AgentOutput o = net->forward(torch::from_blob(x.data(), {1, 1, x.size()}).clone(), h);
      h = o.h_last;
      for (int k = 0; k < 16; ++k) EXPECT_NEAR(o.recurrent[0][0][k].item<float>(), s.recurrent(start + t, k), 1e-5);
    }
  }
}

}  // namespace
}  // namespace metarl

namespace metarl {
namespace {

// For every task: the Bayes machine's readout of its own states is what it did, and stays so
// when the states are slightly off (the projection onto valid beliefs must absorb a good map's
// small errors; the oracle's solver, for one, reads a belief by its support).
TEST(Reference, BayesReadoutIsRobustToSmallErrorsOnEveryTask) {
  for (const auto& v : task_variants()) {
    const auto task = make_task(v.id);
    auto solvers = task->make_solvers();
    std::shared_ptr<BayesSolver> solver = std::move(solvers.front());
    solver->solve();
    const ReferenceSet ref = collect_reference(*task, solver, 6, 2, "sms_test", 3);
    ASSERT_EQ(ref.episodes(), 6) << v.id;
    Rng rng(2, "readout_noise", 0);
    Eigen::MatrixXf noisy = ref.bayes_states.cast<float>();
    for (Eigen::Index i = 0; i < noisy.size(); ++i) noisy.data()[i] += static_cast<float>(1e-4 * rng.normal());
    // Exact states: every action; perturbed ones: all but the few steps that sit on a
    // decision boundary (dynbandit_sym's symmetric beliefs, the cart's action grid).
    for (const bool perturbed : {false, true}) {
      const MachineActions a =
          bayes_readout(*solver, perturbed ? noisy : Eigen::MatrixXf(ref.bayes_states.cast<float>()), ref);
      int differ = 0;
      for (int r = 0; r < ref.steps(); ++r)
        differ += task->spec().action.discrete
                      ? a.index[r] != ref.bayes_actions.index[r]
                      : (a.values.row(r) - ref.bayes_actions.values.row(r)).cwiseAbs().maxCoeff() > 1e-6;
      if (perturbed)
        EXPECT_LE(differ, 0.02 * ref.steps()) << v.id;
      else
        EXPECT_EQ(differ, 0) << v.id;
    }
  }
}

}  // namespace
}  // namespace metarl

namespace metarl {
// A diverged model's states (NaN) used to leave the mapper with no best epoch and crash when
// it restored it; now it is an error naming the cause.
TEST(Mapper, NonFiniteStatesAreAnErrorNotACrash) {
  Eigen::MatrixXf x = Eigen::MatrixXf::Random(40, 3), y = Eigen::MatrixXf::Random(40, 2);
  x(5, 1) = std::numeric_limits<float>::quiet_NaN();
  MapperSettings s;
  s.max_epochs = 5;
  Mapper m(s);
  try {
    m.fit(x, y, 30);
    ADD_FAILURE() << "a mapper fitted NaN inputs";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("inputs are not all finite"), std::string::npos) << e.what();
  }
}
}  // namespace metarl

namespace metarl {
// A diverged run's checkpoint (NaN weights) used to reach the mapper and crash `analyse`
// (and a sweep's analysis stage with it); now the analysis refuses it, naming the parameter.
TEST(Analyse, ADivergedCheckpointIsRefusedBeforeTheSimulation) {
  const std::filesystem::path dir =
      std::filesystem::temp_directory_path() / ("metarl_test_" + std::to_string(::getpid()) + "_nan_analyse");
  std::filesystem::remove_all(dir);
  const RunConfig cfg = RunConfig::from_json(
      json::parse(R"({"task": "tiger_s08", "agent": {"hidden_size": 8}, "train": {"updates": 2, "num_envs": 2}})"),
      "test");
  train(cfg, dir);
  RecurrentAgent net = make_agent(cfg, make_task(cfg.task)->spec());
  const TrainingState st = load_checkpoint(dir / "checkpoints" / "final.pt", *net, {});
  {
    torch::NoGradGuard no_grad;
    net->parameters()[0].view(-1)[0] = std::numeric_limits<float>::quiet_NaN();
  }
  save_checkpoint(dir / "checkpoints" / "final.pt", *net, {}, st);
  AnalyseRequest req;
  req.run_dir = dir;
  req.checkpoints = {"final"};
  try {
    run_analysis(req);
    ADD_FAILURE() << "a NaN model was analysed";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("is not finite (the run diverged)"), std::string::npos) << e.what();
  }
  std::filesystem::remove_all(dir);
}
}  // namespace metarl
