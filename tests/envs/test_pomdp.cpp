// The .POMDP reader, the pomdp task's filter and its solvers. The project's own Tiger file
// (tests/data/pomdp/tiger.POMDP) carries the core checks; the classic problems of data/pomdp
// (scripts/classic_pomdps.py) the rest.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <functional>
#include <map>

#include "core/error.h"
#include "core/files.h"
#include "envs/common/evaluate.h"
#include "envs/common/registry.h"
#include "envs/pomdp/pomdp.h"
#include "envs/pomdp/simplex_lp.h"

namespace metarl {
namespace {
namespace fs = std::filesystem;

const std::string kTigerFile = std::string(METARL_SOURCE_DIR) + "/tests/data/pomdp/tiger.POMDP";
// The classic problems, as the repository writes them (data/pomdp, scripts/classic_pomdps.py).
const fs::path kSharedDir = fs::path(METARL_SOURCE_DIR) / "data" / "pomdp";

std::string shared_file(const std::string& name) { return (kSharedDir / name).string(); }
// Part of the repository: their absence is a broken checkout, not a reason to skip.
bool have_shared() {
  if (!fs::exists(kSharedDir / "tiger.95.POMDP")) ADD_FAILURE() << kSharedDir << " is missing its .POMDP files";
  return true;
}

std::string expect_parse_error(const std::string& text) {
  try {
    parse_pomdp(text, "bad.POMDP");
  } catch (const Error& e) {
    return e.what();
  }
  ADD_FAILURE() << "parsed without error:\n" << text;
  return "";
}

const char* const kHeader = "discount: 0.9\nvalues: reward\nstates: a b c\nactions: x y\nobservations: o p\n";

// ---- the reader ----

TEST(PomdpFile, HandWrittenTigerIsTheTigerProblem) {
  const PomdpModel m = load_pomdp_file(kTigerFile);
  EXPECT_EQ(m.discount, 0.95);
  EXPECT_EQ(m.states, (std::vector<std::string>{"tiger-left", "tiger-right"}));
  EXPECT_EQ(m.actions, (std::vector<std::string>{"listen", "open-left", "open-right"}));
  ASSERT_EQ(m.num_observations(), 2);
  EXPECT_TRUE(m.start.isApprox(Eigen::Vector2d(0.5, 0.5)));
  EXPECT_TRUE(m.transition[0].isApprox(Eigen::Matrix2d::Identity()));
  for (int a = 1; a < 3; ++a) {
    EXPECT_TRUE(m.transition[a].isApprox(Eigen::Matrix2d::Constant(0.5))) << a;
    EXPECT_TRUE(m.observation[a].isApprox(Eigen::Matrix2d::Constant(0.5))) << a;
  }
  Eigen::Matrix2d listen;
  listen << 0.85, 0.15, 0.15, 0.85;
  EXPECT_TRUE(m.observation[0].isApprox(listen));
  Eigen::MatrixXd r(2, 3);
  r << -1, -100, 10, -1, 10, -100;
  EXPECT_TRUE(m.expected_reward().isApprox(r));
  // The wildcard entry was overridden for the doors, whatever s' and o.
  EXPECT_EQ(m.reward[1][0](1, 0), -100);
  EXPECT_EQ(m.reward[0][1](0, 1), -1);
}

TEST(PomdpFile, EveryFormOfTheFormat) {
  const std::string text = std::string(kHeader) +
                           "start include: a 2   # b excluded\n"
                           "T: x identity\n"
                           "T: y : a reset\n"  // row = start
                           "T: y : b uniform\n"
                           "T: y : c\n0 0.25 0.75\n"
                           "T: y : c : 2 0.5\n"  // element override by index ...
                           "T: 1 : c : b 0.5\n"  // ... and by action index
                           "T: y : c : a 0\n"
                           "O: * uniform\n"
                           "O: x : c 1 0\n"
                           "O: x : c : p 0.0\n"
                           "R: x : * 1 2 3 4 5 6\n"  // matrix: s' x o
                           "R: y : a : * -2 -3\n"    // row over o
                           "R: y : b : c : p 7\n";
  const PomdpModel m = parse_pomdp(text, "forms.POMDP");
  EXPECT_TRUE(m.start.isApprox(Eigen::Vector3d(0.5, 0, 0.5)));
  EXPECT_TRUE(m.transition[0].isApprox(Eigen::Matrix3d::Identity()));
  EXPECT_TRUE(m.transition[1].row(0).isApprox(m.start.transpose()));
  EXPECT_TRUE(m.transition[1].row(1).isApprox(Eigen::RowVector3d::Constant(1.0 / 3)));
  EXPECT_TRUE(m.transition[1].row(2).isApprox(Eigen::RowVector3d(0, 0.5, 0.5)));
  EXPECT_TRUE(m.observation[0].row(2).isApprox(Eigen::RowVector2d(1, 0)));
  EXPECT_TRUE(m.observation[1].row(2).isApprox(Eigen::RowVector2d(0.5, 0.5)));
  EXPECT_EQ(m.reward[0][1](2, 1), 6);
  EXPECT_EQ(m.reward[0][2](0, 0), 1);
  EXPECT_EQ(m.reward[1][0](1, 1), -3);
  EXPECT_EQ(m.reward[1][1](2, 1), 7);
  EXPECT_EQ(m.reward[1][1](2, 0), 0);
}

TEST(PomdpFile, CountsCostsAndStartForms) {
  const std::string body = "T: * uniform\nO: * uniform\nR: 0 : * : * : * 2\n";
  const PomdpModel m = parse_pomdp(
      "discount: 1\nvalues: cost\nstates: 3\nactions: 2\nobservations: 3\nstart: 1\n" + body, "counts.POMDP");
  EXPECT_EQ(m.states, (std::vector<std::string>{"0", "1", "2"}));
  EXPECT_TRUE(m.start.isApprox(Eigen::Vector3d(0, 1, 0)));
  EXPECT_EQ(m.reward[0][2](1, 1), -2);  // a cost of 2
  EXPECT_TRUE(m.observation[0].isApprox(Eigen::MatrixXd::Constant(3, 3, 1.0 / 3)));
  const PomdpModel e =
      parse_pomdp("discount: 0.5\nstates: 3\nactions: 1\nobservations: 1\nstart exclude: 0\n" + body, "exclude.POMDP");
  EXPECT_TRUE(e.start.isApprox(Eigen::Vector3d(0, 0.5, 0.5)));
  const PomdpModel v =
      parse_pomdp("discount: 0.5\nstates: 3\nactions: 1\nobservations: 1\nstart: 0.2 0.3 0.5\n" + body, "vec.POMDP");
  EXPECT_TRUE(v.start.isApprox(Eigen::Vector3d(0.2, 0.3, 0.5)));
  const PomdpModel n = parse_pomdp(std::string(kHeader) + "start: b\nT: * identity\nO: * uniform\n", "name.POMDP");
  EXPECT_TRUE(n.start.isApprox(Eigen::Vector3d(0, 1, 0)));
}

TEST(PomdpFile, ErrorsNameTheFileTheLineAndTheExpectation) {
  const std::string ok_body = "T: * identity\nO: * uniform\n";
  struct Case {
    std::string text, expected;
  };
  const std::vector<Case> cases = {
      {"states: 2\nactions: 1\nobservations: 1\n" + ok_body, "no `discount:` line"},
      {"discount: 1.5\n", "bad.POMDP:1: expected a discount in [0, 1], got '1.5'"},
      {"discount: 0.9\nstates: 2\nactions: 1\n" + ok_body, "bad.POMDP:4: no `observations:` line"},
      {std::string(kHeader) + "T: x : a\n0.5 0.4 0.0\nO: * uniform\nT: y identity\n",
       "bad.POMDP:6: T for action 'x' from state 'a' sums to 0.9"},
      {std::string(kHeader) + "T: * identity\n", "O for action 'x' in end state 'a' is never given"},
      {std::string(kHeader) + "T: z identity\n", "bad.POMDP:6: expected action name, index in [0, 2) or *, got 'z'"},
      {std::string(kHeader) + "T: x : a : q 1\n", "bad.POMDP:6: expected state name, index in [0, 3) or *, got 'q'"},
      {std::string(kHeader) + "T: x : a : b 1.5\n", "(a probability in [0, 1]), got 1.5"},
      {std::string(kHeader) + "T: x\n1 0 0\n0 1 0\n", "expected 9 numbers (a T matrix"},
      {std::string(kHeader) + "O: x : a 0.5 nan\n", "bad.POMDP:6: expected 2 numbers (a row of O"},
      {std::string(kHeader) + "R: x : a : b 1\n", "got the end of the file"},
      {std::string(kHeader) + "O: x identity\n", "`identity` needs as many observations as states"},
      {std::string(kHeader) + "start: 0.5 0.5 0.5\n", "bad.POMDP:6: the start distribution sums to 1.5"},
      {std::string(kHeader) + ok_body + "start: uniform\n", "bad.POMDP:8: `start` must come before"},
      {"discount: 0.9\nstates: 0\n", "bad.POMDP:2: expected a number of states in [1, 100000], got 0"},
      {"discount: 0.9\nstates: a a\n", "the states name 'a' appears twice"},
      {"discount: 0.9\nstates: a b\nstates: c\n", "bad.POMDP:3: `states:` declared twice"},
      {"discount: 0.9\nstates: 100000\nactions: 100\nobservations: 100\nT: * identity\n", "too large"},
      {"discount 0.9\n", "bad.POMDP:1: expected ':', got '0.9'"},
      {"hello: 3\n", "bad.POMDP:1: expected a header line"},
  };
  for (const auto& c : cases) {
    const std::string message = expect_parse_error(c.text);
    EXPECT_NE(message.find(c.expected), std::string::npos) << "message: " << message << "\nexpected: " << c.expected;
  }
  try {
    load_pomdp_file("/nonexistent/x.POMDP");
    ADD_FAILURE();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/x.POMDP"), std::string::npos);
  }
}

// Mutated files: each one parses or throws metarl::Error; none crashes, hangs or throws
// anything else.
TEST(PomdpFile, FuzzedInputsParseOrFailCleanly) {
  std::vector<std::string> seeds = {read_file(kTigerFile, "test file")};
  if (have_shared())
    for (const char* f : {"parr95.95.POMDP", "1d.POMDP", "cheese.95.POMDP"})
      seeds.push_back(read_file(shared_file(f), "test file"));
  const std::vector<std::string> pieces = {":",     "*",       " ",       "\n",       "#",      "0",  "1", "-1",
                                           "1e308", "0.5",     "uniform", "identity", "reset",  "T",  "O", "R",
                                           "start", "include", "exclude", "states",   "999999", "nan"};
  Rng rng(7, "fuzz", 0);
  int parsed = 0, rejected = 0;
  for (int k = 0; k < 3000; ++k) {
    std::string text = seeds[rng.below(seeds.size())];
    const int edits = 1 + static_cast<int>(rng.below(4));
    for (int e = 0; e < edits && !text.empty(); ++e) {
      const size_t at = rng.below(text.size());
      switch (rng.below(5)) {
        case 0:
          text.erase(at, 1 + rng.below(20));
          break;
        case 1:
          text.insert(at, pieces[rng.below(pieces.size())]);
          break;
        case 2:
          text[at] = static_cast<char>(rng.below(256));
          break;
        case 3:
          text.resize(at);
          break;
        default:
          text.insert(at, text.substr(rng.below(text.size()), rng.below(40)));
      }
    }
    try {
      parse_pomdp(text, "fuzz.POMDP");
      ++parsed;
    } catch (const Error& e) {
      EXPECT_EQ(std::string(e.what()).rfind("fuzz.POMDP", 0), 0U) << e.what();
      ++rejected;
    }
  }
  EXPECT_GT(parsed, 0);
  EXPECT_GT(rejected, 0);
}

TEST(PomdpFile, LoadsEveryClassicFile) {
  ASSERT_TRUE(have_shared());
  // states, actions, observations, discount (data/pomdp/README.md)
  const std::map<std::string, std::tuple<int, int, int, double>> table = {
      {"tiger.95.POMDP", {2, 3, 2, 0.95}},  {"tiger.aaai.POMDP", {2, 3, 2, 0.75}},
      {"1d.POMDP", {4, 2, 2, 0.75}},        {"parr95.95.POMDP", {7, 3, 6, 0.95}},
      {"4x3.95.POMDP", {11, 4, 6, 0.95}},   {"cheese.95.POMDP", {11, 4, 7, 0.95}},
      {"shuttle.95.POMDP", {8, 3, 5, 0.95}}};
  int seen = 0;
  for (const auto& entry : fs::directory_iterator(kSharedDir)) {
    if (entry.path().extension() != ".POMDP") continue;
    const PomdpModel m = load_pomdp_file(entry.path().string());
    ++seen;
    const auto it = table.find(entry.path().filename().string());
    if (it == table.end()) continue;
    const auto [S, A, O, discount] = it->second;
    EXPECT_EQ(m.num_states(), S) << entry.path();
    EXPECT_EQ(m.num_actions(), A) << entry.path();
    EXPECT_EQ(m.num_observations(), O) << entry.path();
    EXPECT_EQ(m.discount, discount) << entry.path();
  }
  EXPECT_GE(seen, 7);
}

// ---- the task and its exact filter ----

// A random POMDP whose rewards depend on (s, a, s', o), so the reward tells states apart.
PomdpModel random_model(uint64_t seed, int S, int A, int O) {
  Rng rng(seed, "random_pomdp", 0);
  PomdpModel m;
  m.file = "random";
  m.discount = 0.9;
  for (int s = 0; s < S; ++s) m.states.push_back(std::to_string(s));
  for (int a = 0; a < A; ++a) m.actions.push_back(std::to_string(a));
  for (int o = 0; o < O; ++o) m.observations.push_back(std::to_string(o));
  auto law = [&](int n) {
    Eigen::RowVectorXd p(n);
    for (int i = 0; i < n; ++i) p(i) = rng.below(3) == 0 ? 0.0 : rng.uniform();
    p(rng.below(n)) += 0.1;
    return Eigen::RowVectorXd(p / p.sum());
  };
  m.start = law(S).transpose();
  for (int a = 0; a < A; ++a) {
    m.transition.push_back(Eigen::MatrixXd(S, S));
    m.observation.push_back(Eigen::MatrixXd(S, O));
    for (int s = 0; s < S; ++s) {
      m.transition[a].row(s) = law(S);
      m.observation[a].row(s) = law(O);
    }
    m.reward.push_back({});
    for (int s = 0; s < S; ++s) {
      Eigen::MatrixXd r(S, O);
      for (int t = 0; t < S; ++t)
        for (int o = 0; o < O; ++o) r(t, o) = static_cast<double>(rng.below(3));
      m.reward[a].push_back(r);
    }
  }
  return m;
}

// P(s_k | a, o, r history) by summing over every hidden path s_0..s_k.
Eigen::VectorXd brute_force_posterior(const PomdpModel& m, const std::vector<int>& acts, const std::vector<int>& obs,
                                      const std::vector<double>& rewards) {
  const int S = m.num_states(), k = static_cast<int>(acts.size());
  Eigen::VectorXd out = Eigen::VectorXd::Zero(S);
  std::vector<int> path(k + 1, 0);
  std::function<void(int, double)> walk = [&](int t, double w) {
    if (w == 0.0) return;
    if (t == k) {
      out(path[k]) += w;
      return;
    }
    for (int s = 0; s < S; ++s) {
      path[t + 1] = s;
      const int a = acts[t];
      const double match = m.reward[a][path[t]](s, obs[t]) == rewards[t] ? 1.0 : 0.0;
      walk(t + 1, w * m.transition[a](path[t], s) * m.observation[a](s, obs[t]) * match);
    }
  };
  for (int s = 0; s < S; ++s) {
    path[0] = s;
    walk(0, m.start(s));
  }
  return out / out.sum();
}

TEST(PomdpFilter, MatchesBruteForceEnumerationOverHiddenPaths) {
  for (uint64_t seed = 1; seed <= 4; ++seed) {
    const PomdpModel m = random_model(seed, 3, 2, 2);
    auto signals = std::make_shared<const SignalModel>(observation_reward_signal_model(m));
    TaskSpec spec;
    spec.obs_dim = m.num_observations();
    PomdpFilter filter(spec, signals);
    Rng rng(seed, "filter_walk", 0);
    int state = rng.categorical(m.start.data(), m.num_states());
    std::vector<int> acts, obs;
    std::vector<double> rewards;
    for (int t = 0; t < 7; ++t) {
      const int a = static_cast<int>(rng.below(m.num_actions()));
      const Eigen::RowVectorXd to = m.transition[a].row(state);
      const int next = rng.categorical(to.data(), m.num_states());
      const Eigen::RowVectorXd seen = m.observation[a].row(next);
      const int o = rng.categorical(seen.data(), m.num_observations());
      const double r = m.reward[a][state](next, o);
      state = next;
      acts.push_back(a);
      obs.push_back(o);
      rewards.push_back(r);
      std::vector<float> onehot(m.num_observations(), 0.0F);
      onehot[o] = 1.0F;
      filter.update(Action{a, nullptr}, onehot.data(), r);
      const Eigen::VectorXd expected = brute_force_posterior(m, acts, obs, rewards);
      EXPECT_LT((filter.belief() - expected).cwiseAbs().maxCoeff(), 1e-12) << "seed " << seed << " t " << t;
    }
  }
}

TEST(PomdpTask, RegisteredWithTheFilesDiscountAndOneHotObservations) {
  const auto task = make_task("pomdp(file=" + kTigerFile + ",horizon=12)");
  const TaskSpec& spec = task->spec();
  EXPECT_EQ(spec.discount, 0.95);
  EXPECT_EQ(spec.horizon, 12);
  EXPECT_EQ(spec.obs_dim, 2);
  EXPECT_EQ(spec.action.n, 3);
  EXPECT_EQ(spec.action_names[1], "open-left");
  EXPECT_EQ(spec.reward_likelihood, Likelihood::Categorical);
  EXPECT_EQ(spec.reward_values, (std::vector<double>{-100, -1, 10}));
  EXPECT_EQ(make_task(spec.id)->spec().id, spec.id);
  auto env = task->make_env();
  Rng rng(1, "t", 0);
  std::vector<float> obs(2, 9.0F);
  env->reset(rng, obs.data());
  EXPECT_EQ(obs, (std::vector<float>{0, 0}));
  for (int t = 1; t <= 12; ++t) {
    const StepResult r = env->step(Action{0, nullptr}, rng, obs.data());
    EXPECT_EQ(r.reward, -1);
    EXPECT_EQ(obs[0] + obs[1], 1.0F);
    EXPECT_FALSE(r.truncated);
    EXPECT_EQ(r.terminated, t == 12);  // the horizon ends the episode (method §3.4)
  }
}

TEST(PomdpTask, BadParametersAreClearErrors) {
  auto message = [](const std::string& text) {
    try {
      make_task(text);
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(message("pomdp(horizon=5)").find("parameter 'file' is required"), std::string::npos);
  EXPECT_NE(message("pomdp(file=/no/such.POMDP)").find("/no/such.POMDP: cannot open"), std::string::npos);
  EXPECT_NE(message("pomdp(file=3)").find("must be a non-empty string"), std::string::npos);
  EXPECT_NE(message("pomdp(file=" + kTigerFile + ",horizon=0)").find("'horizon' must be an integer"),
            std::string::npos);
}

// Inputs that used to grow without bound: a device (/dev/zero read forever), a directory, a
// token as long as the file.
TEST(PomdpFile, NonRegularFilesAndEndlessTokensAreRefused) {
  for (const char* path : {"/dev/zero", "/dev/urandom", "/tmp"}) {
    try {
      load_pomdp_file(path);
      ADD_FAILURE() << path << " was read";
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find("not a regular file"), std::string::npos) << e.what();
    }
  }
  try {
    parse_pomdp("discount: 0.9\nstates: " + std::string(5000, 'x') + "\n", "long.POMDP");
    ADD_FAILURE() << "a 5000-character token was read";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("long.POMDP:2: a token longer than 1024 characters"), std::string::npos)
        << e.what();
  }
}

// ---- the LP and pruning ----

TEST(PomdpSolvers, SimplexSolvesASmallLp) {
  // max 3x + 2y s.t. x + y <= 4, x + 3y <= 6, x <= 3: optimum (3, 1), value 11.
  Eigen::MatrixXd A(3, 2);
  A << 1, 1, 1, 3, 1, 0;
  const LpResult lp = maximize_lp(Eigen::Vector2d(3, 2), A, Eigen::Vector3d(4, 6, 3));
  ASSERT_EQ(lp.status, LpResult::Status::Optimal);
  EXPECT_NEAR(lp.value, 11.0, 1e-12);
  EXPECT_NEAR(lp.x(0), 3.0, 1e-12);
  EXPECT_NEAR(lp.x(1), 1.0, 1e-12);
  EXPECT_EQ(maximize_lp(Eigen::Vector2d(1, 0), Eigen::MatrixXd::Zero(1, 2), Eigen::VectorXd::Ones(1)).status,
            LpResult::Status::Unbounded);
}

TEST(PomdpSolvers, PruningKeepsExactlyTheVectorsOnTheEnvelope) {
  Rng rng(3, "prune", 0);
  for (int trial = 0; trial < 5; ++trial) {
    const int S = 3 + trial % 2;
    std::vector<AlphaVector> all;
    for (int k = 0; k < 60; ++k) {
      Eigen::VectorXd v(S);
      for (int s = 0; s < S; ++s) v(s) = rng.normal();
      all.push_back({v, k});
    }
    all.push_back(all[5]);  // a duplicate
    const auto kept = prune_alpha_vectors(all);
    EXPECT_LT(kept.size(), all.size());
    // Same upper envelope at random beliefs.
    for (int k = 0; k < 500; ++k) {
      Eigen::VectorXd b(S);
      for (int s = 0; s < S; ++s) b(s) = -std::log(1 - rng.uniform());
      b /= b.sum();
      EXPECT_NEAR(all[best_alpha(all, b)].values.dot(b), kept[best_alpha(kept, b)].values.dot(b), 1e-12);
    }
    // Every kept vector has a witness: a belief where it beats all the others, checked
    // directly rather than trusting the LP.
    for (size_t i = 0; i < kept.size(); ++i) {
      std::vector<AlphaVector> others = kept;
      others.erase(others.begin() + static_cast<std::ptrdiff_t>(i));
      Eigen::VectorXd witness;
      const double margin = alpha_witness(kept[i].values, others, &witness);
      ASSERT_GT(margin, 0.0) << "vector " << i << " of trial " << trial;
      EXPECT_NEAR(witness.sum(), 1.0, 1e-12);
      EXPECT_GE(witness.minCoeff(), 0.0);
      EXPECT_NEAR(kept[i].values.dot(witness) - others[best_alpha(others, witness)].values.dot(witness), margin, 1e-9);
    }
    // And a vector that was dropped has none.
    for (const auto& v : all) {
      Eigen::VectorXd witness;
      bool is_kept = false;
      for (const auto& k : kept) is_kept = is_kept || k.values == v.values;
      if (!is_kept) {
        EXPECT_LE(alpha_witness(v.values, kept, &witness), 1e-9);
      }
    }
  }
}

// ---- solvers against brute force ----

// max_a [b.R_a + g sum_z P(z | b, a) V_{k-1}(b_z)]: the definition of the finite-horizon optimum.
double expectimax(const SignalModel& m, const Eigen::VectorXd& b, int k) {
  if (k == 0) return 0.0;
  double best = -std::numeric_limits<double>::infinity();
  for (int a = 0; a < m.num_actions; ++a) {
    double q = b.dot(m.reward.col(a));
    for (int z : m.signals[a]) {
      Eigen::VectorXd next;
      const double p = m.update(b, a, z, &next);
      if (p > 0) q += m.discount * p * expectimax(m, next, k - 1);
    }
    best = std::max(best, q);
  }
  return best;
}

void check_exact_against_expectimax(const std::string& file, int max_horizon) {
  const PomdpModel model = load_pomdp_file(file);
  for (const SignalModel& m : {observation_reward_signal_model(model), observation_signal_model(model)}) {
    const ExactViResult vi = exact_value_iteration(m, max_horizon);
    ASSERT_TRUE(vi.feasible) << vi.reason;
    Rng rng(1, "beliefs", 0);
    for (int k = 1; k <= max_horizon; ++k) {
      for (int trial = 0; trial < 6; ++trial) {
        Eigen::VectorXd b = m.start;
        if (trial > 0) {
          for (int s = 0; s < m.num_states; ++s) b(s) = -std::log(1 - rng.uniform());
          b /= b.sum();
        }
        const auto& stage = vi.stages[k];
        EXPECT_NEAR(stage[best_alpha(stage, b)].values.dot(b), expectimax(m, b, k), 1e-9)
            << file << " horizon " << k << " belief " << b.transpose();
      }
    }
  }
}

TEST(PomdpSolvers, ExactValueIterationEqualsExpectimaxOnTiger) {
  check_exact_against_expectimax(kTigerFile, 5);
  if (have_shared()) check_exact_against_expectimax(shared_file("tiger.95.POMDP"), 5);
}

TEST(PomdpSolvers, ExactValueIterationEqualsExpectimaxOnClassicFiles) {
  ASSERT_TRUE(have_shared());
  check_exact_against_expectimax(shared_file("1d.POMDP"), 5);
  check_exact_against_expectimax(shared_file("parr95.95.POMDP"), 4);
}

TEST(PomdpSolvers, FiniteHorizonBoundsBracketTheExactValue) {
  for (const std::string& file : {kTigerFile, have_shared() ? shared_file("cheese.95.POMDP") : kTigerFile}) {
    const SignalModel m = observation_reward_signal_model(load_pomdp_file(file));
    const int T = 30;
    const ExactViResult vi = exact_value_iteration(m, T);
    ASSERT_TRUE(vi.feasible) << vi.reason;
    const double exact = vi.stages[T][best_alpha(vi.stages[T], m.start)].values.dot(m.start);
    HsviSettings settings;
    settings.horizon = T;
    settings.relative_gap = 1e-5;
    Hsvi hsvi(m, settings);
    hsvi.solve(m.start);
    EXPECT_TRUE(hsvi.converged()) << file;
    EXPECT_LE(hsvi.lower(m.start, T), exact + 1e-9) << file;
    EXPECT_GE(hsvi.upper(m.start, T), exact - 1e-9) << file;
    EXPECT_LE(hsvi.upper(m.start, T) - hsvi.lower(m.start, T), 1e-5 * std::max(1.0, std::abs(exact)) + 1e-12);
  }
}

// Infinite-horizon bounds on the textbook model against a reference, within 1e-3 relative.
struct Reference {
  std::string file;
  double value;  // NaN: no published value reachable; checked against exact VI instead
  std::string source;
  bool exact_reaches;  // exact VI gets to the horizon where its tail is below 1e-5
};

void check_infinite_bounds(const std::string& path, const Reference& ref) {
  const PomdpModel model = load_pomdp_file(path);
  const SignalModel m = observation_signal_model(model);
  HsviSettings settings;  // horizon 0: infinite
  Hsvi hsvi(m, settings);
  hsvi.solve(m.start);
  const double lo = hsvi.lower(m.start, 0), hi = hsvi.upper(m.start, 0);
  EXPECT_TRUE(hsvi.converged()) << path;
  EXPECT_LE(lo, hi) << path;
  EXPECT_LE(hi - lo, 1e-3 * std::max(std::abs(lo), std::abs(hi))) << path << " [" << lo << ", " << hi << "]";
  if (!std::isnan(ref.value)) {
    EXPECT_LE(lo, ref.value) << path << " (" << ref.source << ")";
    EXPECT_GE(hi, ref.value) << path << " (" << ref.source << ")";
  }
  // An independent bracket from exact VI at a horizon H long enough that the tail
  // g^H max|R| / (1 - g) is below 1e-5: V* is within it of V_H.
  const double max_reward = m.reward.cwiseAbs().maxCoeff();
  const int H = static_cast<int>(std::ceil(std::log(1e-5 * (1 - m.discount) / max_reward) / std::log(m.discount)));
  ExactViLimits limits;
  limits.max_seconds = 20;
  limits.max_vectors = 500;
  const ExactViResult vi = exact_value_iteration(m, H, limits);
  EXPECT_EQ(vi.feasible, ref.exact_reaches) << path << ": " << vi.reason;
  if (vi.feasible) {
    const double vh = vi.stages[H][best_alpha(vi.stages[H], m.start)].values.dot(m.start);
    const double tail = std::pow(m.discount, H) * max_reward / (1 - m.discount);
    EXPECT_LE(lo, vh + tail + 1e-9) << path << " V_" << H << " = " << vh;
    EXPECT_GE(hi, vh - tail - 1e-9) << path << " V_" << H << " = " << vh;
    if (!std::isnan(ref.value)) {
      EXPECT_NEAR(vh, ref.value, tail + 5e-7) << path << " (" << ref.source << ")";
    }
  }
}

TEST(PomdpSolvers, InfiniteHorizonBoundsOnTheHandWrittenTiger) {
  check_infinite_bounds(kTigerFile, {"tiger.POMDP", std::nan(""), "", true});
}

TEST(PomdpSolvers, InfiniteHorizonBoundsBracketThePublishedValues) {
  ASSERT_TRUE(have_shared());
  const std::vector<Reference> refs = {
      // Cassandra's tiger at discount 0.75, V*(uniform) as printed by the R package pomdp (Hahsler &
      // Cassandra), README "Total expected reward: 1.933439" (pomdp-solve, grid method, converged).
      {"tiger.aaai.POMDP", 1.933439, "R package pomdp README, solve_POMDP(Tiger)", true},
      // No published value for these was reachable from this machine (no network): they are
      // checked against exact value iteration where it reaches a 1e-5 tail, and by the closed
      // gap otherwise. Values found: docs/results/pomdp-files.md.
      {"tiger.95.POMDP", std::nan(""), "", true},
      {"1d.POMDP", std::nan(""), "", true},
      {"parr95.95.POMDP", std::nan(""), "", true},
      {"cheese.95.POMDP", std::nan(""), "", true},
      {"4x3.95.POMDP", std::nan(""), "", false},
      {"shuttle.95.POMDP", std::nan(""), "", false},
  };
  for (const auto& ref : refs) check_infinite_bounds(shared_file(ref.file), ref);
}

TEST(PomdpSolvers, ReferencePolicyEarnsItsValueInMonteCarlo) {
  const auto task = make_task("pomdp(file=" + kTigerFile + ",horizon=30)");
  auto solvers = task->make_solvers();
  std::shared_ptr<BayesSolver> reference = std::move(solvers.front());
  reference->solve();
  EXPECT_EQ(reference->info()["method"], "exact_value_iteration");
  BayesPolicy policy(reference);
  const EvalStats mc = evaluate(policy, *task, 20000, 500, 1, "eval", true);
  EXPECT_NEAR(mc.discounted_return.mean(), reference->initial_value(), 3 * mc.discounted_return.sem());
  // The finite-horizon HSVI solver's bounds contain the exact value.
  solvers[1]->solve();
  EXPECT_LE(solvers[1]->initial_value(), reference->initial_value() + 1e-9);
  EXPECT_GE(solvers[1]->info()["upper_bound"].get<double>(), reference->initial_value() - 1e-9);
}

TEST(PomdpSolvers, ExactFallsBackToHsviBeyondItsLimits) {
  PomdpModel m = random_model(9, 4, 3, 3);
  auto signals = std::make_shared<const SignalModel>(observation_reward_signal_model(m));
  TaskSpec spec;
  spec.obs_dim = 3;
  PomdpSolverSettings settings;
  settings.exact.max_vectors = 5;
  settings.hsvi_seconds = 1;
  PomdpFiniteHorizonSolver solver(spec, signals, 20, settings);
  solver.solve();
  const auto info = solver.info();
  EXPECT_EQ(info["method"], "hsvi");
  EXPECT_NE(info["exact_infeasible"].get<std::string>().find("more than 5 vectors"), std::string::npos);
  EXPECT_LE(info["lower_bound"].get<double>(), info["upper_bound"].get<double>());
  EXPECT_EQ(solver.initial_value(), info["lower_bound"].get<double>());
}

}  // namespace
}  // namespace metarl
