#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <csignal>
#include <fstream>

#include "agents/trainer/run_config.h"
#include "analysis/report/welch.h"
#include "app/sweep/archive.h"
#include "app/sweep/report.h"
#include "app/sweep/sweep.h"
#include "core/error.h"
#include "core/files.h"

namespace metarl {
namespace fs = std::filesystem;

namespace {
fs::path fresh_dir(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("metarl_test_" + std::to_string(::getpid()) + "_" + name);
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

// A spec file in `dir` whose config template points at the project's configs.
fs::path write_spec(const fs::path& dir, const std::string& body) {
  const fs::path p = dir / "spec.json";
  std::ofstream(p) << body;
  return p;
}

const std::string kConfigs = std::string(METARL_SOURCE_DIR) + "/configs";

// A sweep of RL² and predictive runs of `variant`'s configs over `seeds` (a JSON list), its
// directory dir/out prepared, for reports over run files written by hand.
SweepSpec kinds_by_seeds_sweep(const fs::path& dir, const std::string& name, const std::string& variant,
                               const std::string& seeds) {
  const SweepSpec spec = load_sweep_spec(
      write_spec(dir, R"J({"name": ")J" + name + R"J(", "config": ")J" + kConfigs + "/" + variant +
                          R"J(/{agent}.json", "axes": {"agent": ["rl2", "predictive"], "seed": )J" + seeds + "}}"));
  prepare_sweep_dir(spec, dir / "out");
  return spec;
}
}  // namespace

TEST(Welch, IncompleteBetaAndStudentTMatchClosedForms) {
  EXPECT_NEAR(regularized_incomplete_beta(0.5, 3.0, 3.0), 0.5, 1e-12);   // symmetric
  EXPECT_NEAR(regularized_incomplete_beta(0.3, 1.0, 1.0), 0.3, 1e-12);   // uniform
  EXPECT_NEAR(regularized_incomplete_beta(0.3, 2.0, 1.0), 0.09, 1e-12);  // x^2
  // One degree of freedom is the Cauchy distribution: P(|T| >= 1) = 1/2.
  EXPECT_NEAR(student_t_two_sided(1.0, 1.0), 0.5, 1e-12);
  // Two: P(|T| >= t) = 1 - t / sqrt(2 + t^2).
  EXPECT_NEAR(student_t_two_sided(2.0, 2.0), 1.0 - 2.0 / std::sqrt(6.0), 1e-12);
  EXPECT_NEAR(student_t_two_sided(-2.0, 2.0), 1.0 - 2.0 / std::sqrt(6.0), 1e-12);
  // Large df approaches the normal: P(|Z| >= 1.959964) = 0.05.
  EXPECT_NEAR(student_t_two_sided(1.959964, 1e7), 0.05, 1e-5);
  EXPECT_NEAR(student_t_two_sided(0.0, 5.0), 1.0, 1e-12);
}

TEST(Welch, StatisticAndDegreesOfFreedomByHand) {
  // a: mean 2.5, var 5/3; b: mean 5, var 20/3 (n = 4 each). se^2 = 5/12 + 5/3 = 25/12.
  const WelchResult r = welch_t_test({1, 2, 3, 4}, {2, 4, 6, 8});
  EXPECT_NEAR(r.t, -2.5 / std::sqrt(25.0 / 12.0), 1e-12);
  const double va = 5.0 / 12.0, vb = 5.0 / 3.0;
  EXPECT_NEAR(r.df, (va + vb) * (va + vb) / (va * va / 3 + vb * vb / 3), 1e-12);
  EXPECT_NEAR(r.p, student_t_two_sided(r.t, r.df), 1e-15);
  EXPECT_GT(r.p, 0.1);
  EXPECT_LT(r.p, 0.2);
  EXPECT_LT(welch_t_test({1.0, 1.1, 0.9, 1.05}, {2.0, 2.1, 1.9, 2.05}).p, 1e-4);
  EXPECT_TRUE(std::isnan(welch_t_test({1.0}, {2.0, 3.0}).p));  // one seed: no test
}

TEST(Sweep, ExpandsTheCartesianProductWithNamesAndValues) {
  const fs::path dir = fresh_dir("spec");
  const fs::path p = write_spec(dir, R"J({"name": "grid", "config": ")J" + kConfigs + R"J(/{variant}/{agent}.json",
      "axes": {"variant": ["tiger_s08", "bandit"], "agent": ["rl2", "predictive"], "seed": [3, 4],
               "agent.bottleneck": [8]},
      "set": {"train.updates": 7}, "eval": {"episodes": 100, "tasks": {"acc": "tiger(accuracy=0.9)"}},
      "slurm": {"time": "00:05:00", "max_parallel": 2}})J");
  const SweepSpec s = load_sweep_spec(p);
  ASSERT_EQ(s.runs.size(), 8u);
  EXPECT_EQ(s.runs[0].name, "tiger_s08-rl2-seed3-bottleneck8");
  EXPECT_EQ(s.runs[1].name, "tiger_s08-rl2-seed4-bottleneck8");  // the last axis varies fastest
  EXPECT_EQ(s.runs[7].name, "bandit-predictive-seed4-bottleneck8");
  EXPECT_EQ(s.runs[7].config["seed"], 4);
  EXPECT_EQ(s.runs[7].config["train"]["updates"], 7);
  EXPECT_EQ(s.runs[7].config["agent"]["bottleneck"], 8);
  EXPECT_EQ(s.runs[7].config["agent"]["kind"], "predictive");  // from the base file
  EXPECT_EQ(s.runs[7].config["task"], "bandit");
  EXPECT_EQ(s.eval_episodes, 100);
  ASSERT_EQ(s.eval_tasks.size(), 1u);
  // sweep.json round-trips, and a second prepare of the same sweep is accepted.
  const SweepSpec back = sweep_from_json(sweep_to_json(s), "test");
  EXPECT_EQ(sweep_to_json(back), sweep_to_json(s));
  prepare_sweep_dir(s, dir / "out");
  EXPECT_NO_THROW(prepare_sweep_dir(s, dir / "out"));
  EXPECT_EQ(run_status(s, dir / "out", s.runs[0]), RunStatus::Pending);
  // The Slurm script: one array task per index given, throttled, and the worker exec'd.
  const std::string script = slurm_script(s, dir / "out", "/usr/bin/metarl", {0, 5});
  EXPECT_NE(script.find("#SBATCH --array=0,5%2\n"), std::string::npos) << script;
  EXPECT_NE(script.find("#SBATCH --time=00:05:00\n"), std::string::npos);
  EXPECT_NE(script.find("#SBATCH --requeue\n"), std::string::npos);
  EXPECT_NE(script.find("exec /usr/bin/metarl sweep-run --sweep "), std::string::npos);
  fs::remove_all(dir);
}

// An axis of named override sets: one change (of one or several keys) per run, applied after
// "set"; "base" changes nothing. Its names are the runs' name parts (and report groups).
TEST(Sweep, NamedOverrideSetsAreOneAxis) {
  const fs::path dir = fresh_dir("spec_sets");
  const SweepSpec s = load_sweep_spec(write_spec(dir, R"J({"name": "one_at_a_time", "config": ")J" + kConfigs +
                                                          R"J(/tiger_s08/rl2.json",
      "axes": {"change": {"base": {}, "wide": {"agent.hidden_size": 128, "train.lr": 0.001},
                          "paper_entropy": {"loss.entropy_coef": 0.003, "loss.entropy_coef_final": -1}},
               "seed": [1, 2]},
      "set": {"train.updates": 7, "train.lr": 0.002}})J"));
  ASSERT_EQ(s.runs.size(), 6u);
  EXPECT_EQ(s.runs[0].name, "base-seed1");
  EXPECT_EQ(s.runs[3].name, "wide-seed2");
  EXPECT_EQ(s.runs[5].name, "paper_entropy-seed2");
  EXPECT_EQ(s.runs[0].config["train"]["lr"], 0.002);  // "set" only
  EXPECT_EQ(s.runs[0].config["agent"]["hidden_size"], 64);
  EXPECT_EQ(s.runs[2].config["agent"]["hidden_size"], 128);
  EXPECT_EQ(s.runs[2].config["train"]["lr"], 0.001);  // the set's value wins over "set"
  EXPECT_EQ(s.runs[2].config["train"]["updates"], 7);
  EXPECT_EQ(s.runs[4].config["loss"]["entropy_coef_final"], -1);
  EXPECT_EQ(s.runs[4].axes["change"], "paper_entropy");
  EXPECT_EQ(sweep_to_json(sweep_from_json(sweep_to_json(s), "test")), sweep_to_json(s));
  auto message = [&](const std::string& axes) {
    try {
      load_sweep_spec(write_spec(
          dir, R"J({"name": "x", "config": ")J" + kConfigs + R"J(/tiger_s08/rl2.json", "axes": )J" + axes + "}"));
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  const std::string bad_key = message(R"J({"change": {"wide": {"agent.hidden_sise": 128}}})J");
  EXPECT_NE(bad_key.find("axes.change.wide.agent.hidden_sise"), std::string::npos) << bad_key;
  const std::string bad_value = message(R"J({"change": {"wide": {"agent.hidden_size": -1}}})J");
  EXPECT_NE(bad_value.find("axes.change.wide.agent.hidden_size"), std::string::npos) << bad_value;
  const std::string not_object = message(R"J({"change": {"wide": 128}})J");
  EXPECT_NE(not_object.find("axes.change.wide: expected an object"), std::string::npos) << not_object;
  const std::string key_axis = message(R"J({"train.lr": {"a": {}}})J");
  EXPECT_NE(key_axis.find("axes.train.lr: a config key takes a list"), std::string::npos) << key_axis;
  const std::string empty = message(R"J({"change": {}})J");
  EXPECT_NE(empty.find("at least one named override set"), std::string::npos) << empty;
  const std::string bad_name = message(R"J({"change": {"a b": {}}})J");
  EXPECT_NE(bad_name.find("set name 'a b'"), std::string::npos) << bad_name;
  fs::remove_all(dir);
}

// A stop that leaves runs never started is no finished sweep, even with no run in progress
// (the signal arrived between runs): a script reading the exit status must see the stop.
TEST(Sweep, ExitStatusReportsAStopThatLeftRunsUnfinished) {
  PoolResult between_runs;
  between_runs.finished = 2;
  between_runs.not_started = 34;
  between_runs.stop_signal = SIGINT;
  EXPECT_EQ(pool_exit_status(between_runs), 130);

  PoolResult during_a_run;
  during_a_run.interrupted = 1;
  during_a_run.stop_signal = SIGTERM;
  EXPECT_EQ(pool_exit_status(during_a_run), 143);

  PoolResult after_the_last = between_runs;  // every run was done when the signal came
  after_the_last.not_started = 0;
  EXPECT_EQ(pool_exit_status(after_the_last), 0);
  after_the_last.failed = 1;
  EXPECT_EQ(pool_exit_status(after_the_last), 1);

  PoolResult no_stop;
  EXPECT_EQ(pool_exit_status(no_stop), 0);
  no_stop.failed = 2;
  EXPECT_EQ(pool_exit_status(no_stop), 1);
}

TEST(Sweep, ChangedSpecIsRefusedForAnExistingSweepDirectory) {
  const fs::path dir = fresh_dir("spec_changed");
  const std::string head =
      R"J({"name": "g", "config": ")J" + kConfigs + R"J(/tiger_s08/rl2.json", "axes": {"seed": [1, 2]},)J";
  const SweepSpec a = load_sweep_spec(write_spec(dir, head + R"J( "set": {"train.updates": 5}})J"));
  prepare_sweep_dir(a, dir / "out");
  const SweepSpec b = load_sweep_spec(write_spec(dir, head + R"J( "set": {"train.updates": 6}})J"));
  EXPECT_THROW(prepare_sweep_dir(b, dir / "out"), Error);
  fs::remove_all(dir);
}

// A sweep directory written while the shared coefficients were a2c.* (its sweep.json's run
// configs under those names) is the same sweep as its spec rewritten to loss.*; an axis under
// the former name still expands, to the same run names.
TEST(Sweep, ASweepWrittenUnderFormerKeyNamesIsTheSameSweep) {
  const fs::path dir = fresh_dir("spec_former_names");
  const std::string head = R"J({"name": "g", "config": ")J" + kConfigs + R"J(/tiger_s08/rl2.json", "axes": )J";
  const SweepSpec now = load_sweep_spec(write_spec(dir, head + R"J({"loss.entropy_coef": [0.1, 0.2]}})J"));
  const SweepSpec then = load_sweep_spec(write_spec(dir, head + R"J({"a2c.entropy_coef": [0.1, 0.2]}})J"));
  ASSERT_EQ(then.runs.size(), 2u);
  EXPECT_EQ(then.runs[1].name, now.runs[1].name);
  EXPECT_EQ(then.runs[1].config["a2c"]["entropy_coef"], 0.2);  // as the file gave it; train maps it
  EXPECT_FALSE(then.runs[1].config["loss"].contains("entropy_coef"));
  // The directory as the old binary wrote it: the old spec, over base configs under the former names.
  json old_dir = sweep_to_json(then);
  for (json& run : old_dir["runs"]) run["config"] = run_config_schema().with_former_names(run["config"]);
  EXPECT_TRUE(old_dir["runs"][0]["config"]["a2c"].contains("value_coef"));
  fs::create_directories(dir / "out");
  std::ofstream(dir / "out" / "sweep.json") << old_dir.dump(2);
  EXPECT_NO_THROW(prepare_sweep_dir(now, dir / "out"));
  std::ofstream(dir / "out" / "sweep.json") << old_dir.dump(2);
  EXPECT_NO_THROW(prepare_sweep_dir(then, dir / "out"));
  const SweepSpec other = load_sweep_spec(write_spec(dir, head + R"J({"loss.entropy_coef": [0.1, 0.3]}})J"));
  EXPECT_THROW(prepare_sweep_dir(other, dir / "out"), Error);
  fs::remove_all(dir);
}

TEST(Sweep, BadSpecsNameTheFileAndKey) {
  const fs::path dir = fresh_dir("spec_bad");
  const std::string cfg = kConfigs + "/{variant}/rl2.json";
  auto message = [&](const std::string& body) {
    try {
      load_sweep_spec(write_spec(dir, body));
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  const std::string m1 =
      message(R"J({"name": "x", "config": ")J" + cfg + R"J(", "axes": {"variant": ["tiger_s08"]}, "sett": {}})J");
  EXPECT_NE(m1.find("spec.json"), std::string::npos) << m1;
  EXPECT_NE(m1.find("unknown key 'sett'"), std::string::npos) << m1;
  const std::string m2 =
      message(R"J({"name": "x", "config": ")J" + cfg + R"J(", "axes": {"variant": ["tiger_s08"], "colour": [1]}})J");
  EXPECT_NE(m2.find("axes.colour"), std::string::npos) << m2;
  const std::string m3 = message(R"J({"name": "x", "config": ")J" + cfg + R"J(", "axes": {"variant": ["nosuch"]}})J");
  EXPECT_NE(m3.find("does not exist"), std::string::npos) << m3;
  const std::string m4 = message(R"J({"name": "x", "config": ")J" + cfg +
                                 R"J(", "axes": {"variant": ["tiger_s08"]}, "set": {"train.updates": -3}})J");
  EXPECT_NE(m4.find("run tiger_s08"), std::string::npos) << m4;
  EXPECT_NE(m4.find("train.updates"), std::string::npos) << m4;
  const std::string m5 = message(R"J({"name": "x", "config": ")J" + cfg + R"J(", "axes": {"variant": []}})J");
  EXPECT_NE(m5.find("non-empty list"), std::string::npos) << m5;
  const std::string m6 =
      message(R"J({"name": "x y", "config": ")J" + cfg + R"J(", "axes": {"variant": ["tiger_s08"]}})J");
  EXPECT_NE(m6.find("name"), std::string::npos) << m6;
  // A placeholder in "set" must be an axis (or {sweeps}): it would reach the config as text.
  const std::string m7 =
      message(R"J({"name": "x", "config": ")J" + cfg +
              R"J(", "axes": {"variant": ["tiger_s08"]}, "set": {"train.init_checkpoint": "{sweep}/a.pt"}})J");
  EXPECT_NE(m7.find("set.train.init_checkpoint: placeholder {sweep} is not an axis"), std::string::npos) << m7;
  const std::string m8 =
      message(R"J({"name": "x", "config": ")J" + cfg +
              R"J(", "axes": {"variant": ["tiger_s08"]}, "set": {"train.init_checkpoint": "{variant}.pt"}})J");
  EXPECT_EQ(m8.find("placeholder"), std::string::npos) << m8;
  fs::remove_all(dir);
}

// Runs of a kinds-by-seeds sweep written by hand, with numbers whose aggregates are known.
// Returns: rl2 1, 2, 3; predictive 2, 3, 4. SMS D_s M->B (bottleneck): predictive trained
// ~0.01 against ~0.5 untrained (bold); rl2 trained ~0.2 (worse than predictive: not bold).
// Their sms.json has no "bayes_state", as files written before the option existed.
void write_synthetic_runs(const SweepSpec& spec, const fs::path& sweep) {
  for (const SweepRun& run : spec.runs) {
    const fs::path r = run_dir_of(sweep, run);
    fs::create_directories(r / "analysis");
    const std::string kind = run.axes["agent"];
    const int seed = run.axes["seed"];
    const double ret = (kind == "rl2" ? 0.0 : 1.0) + seed;
    write_file_atomic(r / "config.json", json({{"agent", {{"kind", kind}}}, {"seed", seed}}).dump());
    json eval = {
        {"task", "tiger_s08"},           {"return_mean", ret},   {"bayes_return", 5.0},    {"random_return", 0.0},
        {"normalized_score", ret / 5.0}, {"solved", ret >= 3.0}, {"solved_threshold", 3.0}};
    if (kind == "predictive") eval["return_cv_mean"] = ret + 0.5;  // as if the exact Bayes return were 5.5
    write_file_atomic(r / "eval.json", eval.dump());
    write_file_atomic(r / "metrics.csv", "update,env_steps,wall_s,charts/episode_return\n10,100,1.5," +
                                             std::to_string(ret - 1) + "\n20,200,3.0," + std::to_string(ret) + "\n");
    json sms;
    const double trained = kind == "rl2" ? 0.2 + 0.01 * seed : 0.01 + 0.001 * seed;
    for (const char* layer : {"bottleneck", "recurrent"})
      for (const char* dir_name : {"meta_to_bayes", "bayes_to_meta"}) {
        sms["checkpoints"]["final"][layer][dir_name] = {{"D_s", trained}, {"D_o", 0.1}};
        sms["checkpoints"]["untrained"][layer][dir_name] = {{"D_s", 0.5 + 0.01 * seed}, {"D_o", 0.1}};
      }
    write_file_atomic(r / "analysis" / "sms.json", sms.dump());
    // Provenance: rl2 seed 1 from before provenance.json; predictive seed 3 resumed by another build.
    json provenance = json::array({{{"build", "metarl t (commit a)"}, {"from_update", 0}}});
    if (kind == "predictive" && seed == 3)
      provenance.push_back({{"build", "metarl t (commit b)"}, {"from_update", 10}});
    if (!(kind == "rl2" && seed == 1)) write_file_atomic(r / "provenance.json", provenance.dump());
  }
}

TEST(SweepReport, AggregatesSyntheticRunsAsExpected) {
  const fs::path dir = fresh_dir("report");
  const SweepSpec spec = kinds_by_seeds_sweep(dir, "syn", "tiger_s08", "[1, 2, 3]");
  const fs::path sweep = dir / "out";
  write_synthetic_runs(spec, sweep);
  const SweepReport rep = write_sweep_report({sweep}, sweep / "report");
  EXPECT_EQ(rep.summary["bayes_state"], "belief_and_steps_to_go");  // the default before the option
  EXPECT_EQ(
      rep.summary["builds"],
      json::parse(R"J([{"build": "metarl t (commit a)", "runs": 5}, {"build": "metarl t (commit b)", "runs": 1}])J"));
  EXPECT_EQ(rep.summary["builds_not_recorded"], 1);
  EXPECT_NE(rep.markdown.find("Trained by metarl t (commit a) (5 runs); metarl t (commit b) (1 run); not recorded "
                              "for 1 run."),
            std::string::npos)
      << rep.markdown;
  const json& returns = rep.summary["returns"];
  ASSERT_EQ(returns.size(), 2u);
  EXPECT_EQ(returns[0]["agent"], "rl2");
  EXPECT_NEAR(returns[0]["return"]["mean"].get<double>(), 2.0, 1e-12);
  EXPECT_NEAR(returns[0]["return"]["std"].get<double>(), 1.0, 1e-12);
  EXPECT_NEAR(returns[1]["normalized_score"]["mean"].get<double>(), 0.6, 1e-12);
  EXPECT_NEAR(returns[0]["gap_to_bayes"]["mean"].get<double>(), 3.0, 1e-12);  // 5 - 2
  EXPECT_TRUE(returns[0]["return_cv"].is_null());                             // no exact Bayes return
  EXPECT_NEAR(returns[1]["return_cv"]["mean"].get<double>(), 3.5, 1e-12);
  EXPECT_NE(rep.markdown.find("| 3.00 ± 1.00 | 2.000 ± 1.000 | 3.500 ± 1.000 |"), std::string::npos) << rep.markdown;
  EXPECT_EQ(returns[0]["solved"], 1);  // rl2: only seed 3 reaches 3
  EXPECT_EQ(returns[1]["solved"], 2);
  EXPECT_TRUE(returns[0]["solved_seed_mean"].is_null());  // method §1.8 needs >= 5 seeds
  EXPECT_EQ(returns[0]["threshold"], 3.0);
  EXPECT_NE(rep.markdown.find("– (3 seeds; mean < 3)"), std::string::npos) << rep.markdown;
  EXPECT_NEAR(returns[0]["train_seconds"]["mean"].get<double>(), 3.0, 1e-12);
  // Kinds compared: predictive (2, 3, 4) against rl2 (1, 2, 3), sampled returns since rl2 has no
  // control variate: t = 1 / sqrt(1/3 + 1/3), df = 4, p = 1 - x(3 - x^2)/2 with x = t / sqrt(t^2 + 4).
  ASSERT_EQ(rep.summary["kinds_compared"].size(), 1u);
  const json& cmp = rep.summary["kinds_compared"][0];
  EXPECT_EQ(cmp["agent"], "predictive");
  EXPECT_EQ(cmp["against"], "rl2");
  EXPECT_FALSE(cmp["control_variate"].get<bool>());
  EXPECT_NEAR(cmp["difference"].get<double>(), 1.0, 1e-12);
  EXPECT_NEAR(cmp["t"].get<double>(), std::sqrt(1.5), 1e-12);
  EXPECT_NEAR(cmp["df"].get<double>(), 4.0, 1e-12);
  const double x = std::sqrt(1.5) / std::sqrt(1.5 + 4.0);
  EXPECT_NEAR(cmp["p"].get<double>(), 1.0 - x * (3.0 - x * x) / 2.0, 1e-9);
  EXPECT_NE(rep.markdown.find("| tiger_s08 | its own | predictive − rl2 | 3 / 3 | 1.000 | 1.22 | 4.0 | 0.2879 |"),
            std::string::npos)
      << rep.markdown;
  int checked = 0;
  for (const auto& cell : rep.summary["sms"]) {
    if (cell["measure"] != "D_s" || cell["layer"] != "bottleneck" || cell["direction"] != "meta_to_bayes") continue;
    ++checked;
    EXPECT_EQ(cell["bold"].get<bool>(), cell["agent"] == "predictive") << cell.dump();
  }
  EXPECT_EQ(checked, 2);
  for (const auto& cell : rep.summary["sms"])
    if (cell["measure"] == "D_o") {
      EXPECT_FALSE(cell["bold"].get<bool>());  // equal to untrained: not bold
    }
  // SMS compared (C3, C4): per direction, predictive's bottleneck against rl2's and each kind's
  // recurrent layer against its bottleneck (equal here: difference 0).
  const json& sms_cmp = rep.summary["sms_compared"];
  ASSERT_EQ(sms_cmp.size(), 6u);
  int kinds_rows = 0;
  for (const auto& c : sms_cmp) {
    if (c["a"] == "predictive bottleneck" && c["b"] == "rl2 bottleneck") {
      ++kinds_rows;
      EXPECT_NEAR(c["difference"].get<double>(), 0.012 - 0.22, 1e-12);
      EXPECT_NEAR(c["t"].get<double>(), -0.208 / std::sqrt(1e-6 / 3 + 1e-4 / 3), 1e-6);
    } else {
      EXPECT_NEAR(c["difference"].get<double>(), 0.0, 1e-12) << c.dump();
    }
  }
  EXPECT_EQ(kinds_rows, 2);
  EXPECT_NE(rep.markdown.find("| tiger_s08 | D_s B→M | predictive bottleneck − rl2 bottleneck | 3 / 3 | -20.800 |"),
            std::string::npos)
      << rep.markdown;
  // Pooled: predictive's bottleneck relative to itself has mean exactly 1.
  for (const auto& p : rep.summary["pooled"])
    if (p["agent"] == "predictive" && p["layer"] == "bottleneck") {
      EXPECT_NEAR(p["relative"]["mean"].get<double>(), 1.0, 1e-12);
    }
  EXPECT_NE(rep.markdown.find("**1.20 ± 0.10**"), std::string::npos) << rep.markdown;  // predictive D_s M→B
  EXPECT_NE(rep.latex.find("\\textbf{1.20±0.10}"), std::string::npos) << rep.latex;
  for (const char* f : {"report.md", "report.json", "sms_tables.tex", "sms_pooled.svg", "curves_tiger_s08.svg"})
    EXPECT_TRUE(fs::exists(sweep / "report" / f)) << f;
  // Two sweeps in one report: each kind labelled by its sweep (a repeated name by its directory).
  const SweepReport two = write_sweep_report({sweep, sweep}, dir / "two");
  ASSERT_EQ(two.summary["returns"].size(), 4u);
  EXPECT_EQ(two.summary["returns"][0]["agent"], "rl2 [syn]");
  EXPECT_NE(two.summary["returns"][2]["agent"].get<std::string>().find(sweep.filename().string()), std::string::npos);
  fs::remove_all(dir);
}

// The report names the Bayes state its SMS values were computed against (sms.json's field, or
// the words older files used) and refuses to pool or compare runs analysed against two.
TEST(SweepReport, RefusesToPoolSmsAcrossBayesStates) {
  const fs::path dir = fresh_dir("report_states");
  const SweepSpec spec = kinds_by_seeds_sweep(dir, "states", "tiger_s08", "[1, 2, 3]");
  const fs::path sweep = dir / "out";
  write_synthetic_runs(spec, sweep);
  auto set_state = [&](const SweepRun& run, const json& state) {
    const fs::path f = run_dir_of(sweep, run) / "analysis" / "sms.json";
    json sms = load_json_file(f.string());
    sms["bayes_state"] = state;
    write_file_atomic(f, sms.dump());
  };
  for (const SweepRun& run : spec.runs) set_state(run, "belief (2 entries) alone");  // as de84aba wrote it
  EXPECT_EQ(write_sweep_report({sweep}, dir / "r1").summary["bayes_state"], "belief");
  set_state(spec.runs[0], "belief");
  const SweepReport rep = write_sweep_report({sweep}, dir / "r2");
  EXPECT_EQ(rep.summary["bayes_state"], "belief");
  EXPECT_NE(rep.markdown.find("Bayes state: the belief alone (`analysis.bayes_state` belief"), std::string::npos);
  set_state(spec.runs[1], "belief (2 entries), then steps-to-go / horizon");
  try {
    write_sweep_report({sweep}, dir / "r3");
    ADD_FAILURE() << "a report pooled two Bayes states";
  } catch (const Error& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("analysed against different Bayes states"), std::string::npos) << m;
    EXPECT_NE(m.find("belief_and_steps_to_go (1): " + spec.runs[1].name), std::string::npos) << m;
    EXPECT_NE(m.find("belief (" + std::to_string(spec.runs.size() - 1) + "): "), std::string::npos) << m;
  }
  EXPECT_FALSE(fs::exists(dir / "r3" / "report.json"));  // nothing half-written
  // Every run on the belief again, in either spelling: reported; a field of another type: an error.
  set_state(spec.runs[1], "belief");
  EXPECT_NO_THROW(write_sweep_report({sweep}, dir / "r4"));
  set_state(spec.runs[2], 7);
  try {
    write_sweep_report({sweep}, dir / "r5");
    ADD_FAILURE() << "a number accepted as a Bayes state";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("sms.json: key 'bayes_state': expected a string"), std::string::npos)
        << e.what();
  }
  fs::remove_all(dir);
}

}  // namespace metarl

namespace metarl {
// method §1.8 over 5 seeds: the seed mean decides, not the count of solved runs, and the
// control variate replaces the sampled mean where every run has it.
TEST(SweepReport, SolvedBySeedMeanOverFiveSeeds) {
  const fs::path dir = fresh_dir("report_rule");
  const SweepSpec spec = kinds_by_seeds_sweep(dir, "rule", "tiger_s08", "[1, 2, 3, 4, 5]");
  const fs::path sweep = dir / "out";
  for (const SweepRun& run : spec.runs) {
    const fs::path r = run_dir_of(sweep, run);
    fs::create_directories(r);
    const std::string kind = run.axes["agent"];
    const int seed = run.axes["seed"];
    // rl2: 2.9 x 4 and a collapsed -10: 4 of 5 runs solved, the mean (0.32) is not.
    // predictive: sampled 2.8 (no run solved on its own), control variate 3.05: solved.
    const double ret = kind == "rl2" ? (seed == 5 ? -10.0 : 2.9) : 2.8;
    const json config = {{"agent", {{"kind", kind}, {"hidden_size", 256}}},
                         {"train", {{"updates", kind == "rl2" ? 300000 : 3000000}}},
                         {"seed", seed}};
    write_file_atomic(r / "config.json", config.dump());
    json eval = {{"task", "tiger_s08"},      {"return_mean", ret},   {"bayes_return", 3.4},    {"random_return", -45.0},
                 {"normalized_score", 0.99}, {"solved", ret >= 2.9}, {"solved_threshold", 2.9}};
    if (kind == "predictive") eval["return_cv_mean"] = 3.05;
    write_file_atomic(r / "eval.json", eval.dump());
  }
  const SweepReport rep = write_sweep_report({sweep}, sweep / "report");
  const json& returns = rep.summary["returns"];
  ASSERT_EQ(returns.size(), 2u);
  EXPECT_EQ(returns[0]["solved"], 4);
  EXPECT_EQ(returns[0]["solved_seed_mean"], false);
  EXPECT_EQ(returns[1]["solved"], 0);
  EXPECT_EQ(returns[1]["solved_seed_mean"], true);
  EXPECT_NE(rep.markdown.find("| 4/5 | no (>= 2.9) |"), std::string::npos) << rep.markdown;
  EXPECT_NE(rep.markdown.find("| 0/5 | yes (>= 2.9) |"), std::string::npos) << rep.markdown;
  // Each cell records its training budget.
  EXPECT_EQ(returns[0]["budget"], json({{"updates", 300000}, {"hidden_size", 256}}));
  EXPECT_EQ(returns[1]["budget"]["updates"], 3000000);
  EXPECT_NE(rep.markdown.find("| 300000 × 256 |"), std::string::npos) << rep.markdown;
  // rl2 has no control variate, so the kinds are compared on sampled returns: 2.8 against 0.32.
  EXPECT_NEAR(rep.summary["kinds_compared"][0]["difference"].get<double>(), 2.8 - (4 * 2.9 - 10.0) / 5, 1e-12);
  EXPECT_FALSE(rep.summary["kinds_compared"][0]["control_variate"].get<bool>());
  fs::remove_all(dir);
}

// Learning speed from synthetic training curves (10 logging rows of 100 updates, Bayes return
// 10, so 90% is 9 and a window of 5 rows of 0 or 10 reaches it only when all 5 are 10).
// predictive seed s: 10 from row s on -> reached at update 100 (s + 4), curve mean 11 - s;
// rl2 seeds 1, 2: from row s + 2 -> 700, 800, means 8, 7; rl2 seed 3 from row 7: never, mean 4.
// The time to solve against the threshold 5 (3 of the 5 rows at 10; wall 2 s a row): predictive
// at row 5 on every seed (the first full window); rl2 at rows 5, 6 and 9.
TEST(SweepReport, LearningSpeedFromTrainingCurves) {
  const fs::path dir = fresh_dir("report_speed");
  const SweepSpec spec = kinds_by_seeds_sweep(dir, "speed", "oracle", "[1, 2, 3]");
  const fs::path sweep = dir / "out";
  for (const SweepRun& run : spec.runs) {
    const fs::path r = run_dir_of(sweep, run);
    fs::create_directories(r);
    const std::string kind = run.axes["agent"];
    const int seed = run.axes["seed"];
    const int first_high = kind == "predictive" ? seed : seed + 2 + (seed == 3 ? 2 : 0);
    write_file_atomic(r / "config.json", json({{"agent", {{"kind", kind}}}, {"seed", seed}}).dump());
    write_file_atomic(r / "eval.json", json({{"task", "oracle"},
                                             {"return_mean", 1.0},
                                             {"bayes_return", 10.0},
                                             {"random_return", 0.0},
                                             {"normalized_score", 0.1},
                                             {"solved_threshold", 5.0}})
                                           .dump());
    std::string csv = "update,env_steps,wall_s,charts/episode_return\n";
    for (int row = 1; row <= 10; ++row)
      csv += std::to_string(100 * row) + "," + std::to_string(1000 * row) + "," + std::to_string(2 * row) + "," +
             (row >= first_high ? "10" : "0") + "\n";
    write_file_atomic(r / "metrics.csv", csv);
  }
  const SweepReport rep = write_sweep_report({sweep}, sweep / "report");
  const json& speed = rep.summary["learning_speed"];
  ASSERT_EQ(speed.size(), 2u);
  EXPECT_EQ(speed[0]["agent"], "rl2");
  EXPECT_EQ(speed[0]["reached"], 2);
  EXPECT_NEAR(speed[0]["updates_to_fraction"]["mean"].get<double>(), 750.0, 1e-9);
  EXPECT_NEAR(speed[0]["curve_mean_return"]["mean"].get<double>(), 19.0 / 3.0, 1e-9);
  EXPECT_EQ(speed[1]["reached"], 3);
  EXPECT_NEAR(speed[1]["updates_to_fraction"]["mean"].get<double>(), 600.0, 1e-9);
  EXPECT_NEAR(speed[1]["curve_mean_return"]["mean"].get<double>(), 9.0, 1e-9);
  EXPECT_EQ(speed[0]["solved"], 3);
  EXPECT_EQ(speed[0]["updates_to_solve"]["values"], json({500.0, 600.0, 900.0}));
  EXPECT_EQ(speed[0]["seconds_to_solve"]["values"], json({10.0, 12.0, 18.0}));
  EXPECT_EQ(speed[1]["updates_to_solve"]["values"], json({500.0, 500.0, 500.0}));
  EXPECT_NE(rep.markdown.find("| 2/3 | 750 ± 71 | 3/3 | 667 ± 208 | 13.3 ± 4.2 |"), std::string::npos) << rep.markdown;
  // rl2 seed 3 never reached 90%: only the curve means are compared.
  const json& cmp = rep.summary["learning_speed_compared"];
  ASSERT_EQ(cmp.size(), 1u);
  EXPECT_EQ(cmp[0]["measure"], "training-curve mean return");
  EXPECT_NEAR(cmp[0]["difference"].get<double>(), 9.0 - 19.0 / 3.0, 1e-9);
  EXPECT_NE(rep.markdown.find("| oracle | rl2 | 3 | 6.333 ± 2.082 | 2/3 |"), std::string::npos) << rep.markdown;
  // A negative Bayes return (dynamic Tiger) has no 90% target: no verdict, not "never".
  for (const SweepRun& run : spec.runs) {
    const fs::path f = run_dir_of(sweep, run) / "eval.json";
    json eval = load_json_file(f.string());
    eval["bayes_return"] = -10.0;
    write_file_atomic(f, eval.dump());
  }
  const SweepReport negative = write_sweep_report({sweep}, sweep / "report");
  EXPECT_EQ(negative.summary["learning_speed"][0]["judged"], 0);
  EXPECT_NE(negative.markdown.find("| – | – (no positive Bayes return) | 3/3 |"), std::string::npos)
      << negative.markdown;
  ASSERT_EQ(negative.summary["learning_speed_compared"].size(), 1u);  // the curve means only
  fs::remove_all(dir);
}

// {sweeps}: the directory holding the sweep's own, so a sweep finds another's runs there.
TEST(Sweep, SweepsPlaceholderNamesTheDirectoryHoldingTheSweep) {
  const fs::path dir = fresh_dir("sweeps_placeholder");
  SweepSpec spec = load_sweep_spec(write_spec(dir, R"J({"name": "t", "config": ")J" + kConfigs +
                                                       R"J(/tiger_s08/{agent}.json",
      "axes": {"agent": ["rl2"], "seed": [2]},
      "set": {"train.init_checkpoint": "{sweeps}/pre/runs/{agent}-seed{seed}/checkpoints/final.pt"}})J"));
  EXPECT_EQ(spec.runs[0].config["train"]["init_checkpoint"], "{sweeps}/pre/runs/rl2-seed2/checkpoints/final.pt");
  bind_sweep_dir(spec, dir / "all" / "t");
  EXPECT_EQ(spec.runs[0].config["train"]["init_checkpoint"].get<std::string>(),
            (fs::absolute(dir) / "all" / "pre/runs/rl2-seed2/checkpoints/final.pt").lexically_normal().string());
  fs::remove_all(dir);
}

TEST(Sweep, EveryShippedExperimentExpands) {
  int files = 0;
  for (const auto& e : std::filesystem::directory_iterator(kConfigs + "/experiments")) {
    if (e.path().extension() != ".json") continue;
    ++files;
    const SweepSpec s = load_sweep_spec(e.path());
    // Pilots may run 2 seeds; a verdict by method §1.8 needs 5, which the report checks.
    EXPECT_FALSE(s.runs.empty()) << e.path();
  }
  EXPECT_GE(files, 7);
}
}  // namespace metarl

namespace metarl {
// A run whose worker failed (failed.json) is "failed" in the status and listed as failed, with
// its stage and error, in the report, not as "not evaluated yet".
TEST(SweepReport, FailedRunsAreMarkedFailed) {
  const fs::path dir = fresh_dir("report_failed");
  const SweepSpec spec = load_sweep_spec(write_spec(
      dir, R"J({"name": "fail", "config": ")J" + kConfigs + R"J(/tiger_s08/rl2.json", "axes": {"seed": [1, 2, 3]}})J"));
  const fs::path sweep = dir / "out";
  prepare_sweep_dir(spec, sweep);
  for (const SweepRun& run : spec.runs) {
    const fs::path r = run_dir_of(sweep, run);
    write_file_atomic(r / "config.json", json({{"agent", {{"kind", "rl2"}}}, {"seed", run.axes["seed"]}}).dump());
    if (run.axes["seed"] == 2) {
      write_file_atomic(r / kFailedFile, json({{"stage", "train"}, {"error", "training diverged at update 7"}}).dump());
      continue;
    }
    write_file_atomic(r / "checkpoints" / "final.pt", "x");
    json eval = {{"task", "tiger_s08"},     {"return_mean", 1.0}, {"bayes_return", 5.0},    {"random_return", 0.0},
                 {"normalized_score", 0.2}, {"solved", false},    {"solved_threshold", 3.0}};
    write_file_atomic(r / "eval.json", eval.dump());
  }
  EXPECT_EQ(run_status(spec, sweep, spec.runs[1]), RunStatus::Failed);
  EXPECT_STREQ(status_name(RunStatus::Failed), "failed");
  EXPECT_EQ(run_status(spec, sweep, spec.runs[0]), RunStatus::Done);
  const SweepReport rep = write_sweep_report({sweep}, sweep / "report");
  ASSERT_EQ(rep.summary["failed"].size(), 1u);
  EXPECT_EQ(rep.summary["failed"][0]["run"], "seed2");
  EXPECT_TRUE(rep.summary["missing"].empty());
  EXPECT_NE(rep.markdown.find("- `seed2` (train): training diverged at update 7"), std::string::npos) << rep.markdown;
  fs::remove_all(dir);
}
}  // namespace metarl

namespace metarl {
// The archive keeps each finished run's results (not its checkpoints or failure records); a
// report made from the archive equals the sweep's; restored into a new sweep directory its
// runs are done, the others still to run; a changed config or a run trained there already is
// refused.
TEST(SweepArchive, KeepsResultsReportsAlikeAndRestoresFinishedRuns) {
  const fs::path dir = fresh_dir("archive");
  const SweepSpec spec = kinds_by_seeds_sweep(dir, "arc", "tiger_s08", "[1, 2, 3]");
  const fs::path sweep = dir / "out";
  const auto run_named = [&](const std::string& name) {
    return *std::find_if(spec.runs.begin(), spec.runs.end(), [&](const SweepRun& r) { return r.name == name; });
  };
  const SweepRun first = run_named("rl2-seed1"), unevaluated = run_named("rl2-seed3");
  for (const SweepRun& run : spec.runs) {
    const fs::path r = run_dir_of(sweep, run);
    const int seed = run.axes["seed"];
    write_file_atomic(r / "config.json", json({{"agent", {{"kind", run.axes["agent"]}}}, {"seed", seed}}).dump());
    write_file_atomic(r / "checkpoints" / "final.pt", "weights");
    if (seed == 3) continue;  // trained, not evaluated yet
    write_file_atomic(r / "eval.json", json({{"task", "tiger_s08"},
                                             {"return_mean", seed},
                                             {"bayes_return", 5.0},
                                             {"random_return", 0.0},
                                             {"normalized_score", seed / 5.0},
                                             {"solved", false},
                                             {"solved_threshold", 3.0}})
                                           .dump());
    write_file_atomic(r / "metrics.csv", "update,env_steps,wall_s,charts/episode_return\n10,100,1.5,0.5\n");
    write_file_atomic(r / "analysis" / "sms.json", "{}");
    write_file_atomic(r / "train.log", "log");
  }
  const fs::path archive = dir / "kept";
  EXPECT_EQ(write_run_archive(sweep, archive), 4);
  const fs::path kept_run = run_dir_of(archive, first);
  for (const char* f : {"config.json", "eval.json", "metrics.csv", "analysis/sms.json"})
    EXPECT_TRUE(fs::exists(kept_run / f)) << f;
  EXPECT_FALSE(fs::exists(kept_run / "checkpoints"));
  EXPECT_FALSE(fs::exists(kept_run / "train.log"));
  EXPECT_FALSE(fs::exists(run_dir_of(archive, unevaluated)));
  // As text: the empty SMS tables' p values are NaN, which is unequal to itself as a json.
  const std::string reported = write_sweep_report({sweep}, dir / "r1").summary.dump();
  EXPECT_EQ(write_sweep_report({archive}, dir / "r2").summary.dump(), reported);

  const fs::path again = dir / "again";
  prepare_sweep_dir(spec, again);
  EXPECT_EQ(restore_runs(spec, again, archive), 4);
  EXPECT_EQ(run_status(spec, again, first), RunStatus::Done);
  EXPECT_TRUE(fs::exists(run_dir_of(again, first) / kRestoredFile));
  EXPECT_EQ(run_status(spec, again, unevaluated), RunStatus::Pending);
  EXPECT_EQ(restore_runs(spec, again, archive), 0);  // done already
  EXPECT_EQ(write_sweep_report({again}, dir / "r3").summary.dump(), reported);
  // Kept again from the restored sweep: the same results, without the restore record.
  EXPECT_EQ(write_run_archive(again, dir / "kept2"), 4);
  EXPECT_TRUE(fs::exists(run_dir_of(dir / "kept2", first) / "eval.json"));
  EXPECT_FALSE(fs::exists(run_dir_of(dir / "kept2", first) / kRestoredFile));

  // With the checkpoints an analysis reads: untrained.pt and final.pt, not the periodic ones;
  // a restore brings them along.
  for (const SweepRun& run : spec.runs) {
    write_file_atomic(run_dir_of(sweep, run) / "checkpoints" / "untrained.pt", "initial weights");
    write_file_atomic(run_dir_of(sweep, run) / "checkpoints" / "update_5.pt", "periodic");
  }
  EXPECT_EQ(write_run_archive(sweep, dir / "kept_pt", true), 4);
  EXPECT_EQ(read_file(run_dir_of(dir / "kept_pt", first) / "checkpoints" / "final.pt"), "weights");
  EXPECT_EQ(read_file(run_dir_of(dir / "kept_pt", first) / "checkpoints" / "untrained.pt"), "initial weights");
  EXPECT_FALSE(fs::exists(run_dir_of(dir / "kept_pt", first) / "checkpoints" / "update_5.pt"));
  EXPECT_EQ(write_sweep_report({dir / "kept_pt"}, dir / "r4").summary.dump(), reported);
  const fs::path with_pt = dir / "with_pt";
  prepare_sweep_dir(spec, with_pt);
  EXPECT_EQ(restore_runs(spec, with_pt, dir / "kept_pt"), 4);
  EXPECT_EQ(read_file(run_dir_of(with_pt, first) / "checkpoints" / "final.pt"), "weights");
  EXPECT_FALSE(fs::exists(run_dir_of(again, first) / "checkpoints"));  // the plain archive kept none

  // Another config for the same run names: refused, naming the run.
  const SweepSpec other = load_sweep_spec(
      write_spec(dir, R"J({"name": "arc", "config": ")J" + kConfigs +
                          R"J(/tiger_s08/{agent}.json", "axes": {"agent": ["rl2", "predictive"], "seed": [1, 2, 3]},
                    "set": {"train.updates": 7}})J"));
  prepare_sweep_dir(other, dir / "third");
  try {
    restore_runs(other, dir / "third", archive);
    ADD_FAILURE() << "a changed config was restored";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("run rl2-seed1 was trained with another config"), std::string::npos)
        << e.what();
  }
  // A run directory with a training of its own is never overwritten.
  const fs::path fourth = dir / "fourth";
  prepare_sweep_dir(spec, fourth);
  write_file_atomic(run_dir_of(fourth, first) / "config.json", "{}");
  EXPECT_THROW(restore_runs(spec, fourth, archive), Error);
  EXPECT_EQ(read_file(run_dir_of(fourth, first) / "config.json"), "{}");
  EXPECT_THROW(restore_runs(spec, fourth, dir / "r1"), Error);  // not an archive
  // A sweep that also analyses takes only the kept runs that hold their analysis.
  const SweepSpec analysed = load_sweep_spec(
      write_spec(dir, R"J({"name": "arc", "config": ")J" + kConfigs +
                          R"J(/tiger_s08/{agent}.json", "axes": {"agent": ["rl2", "predictive"], "seed": [1, 2, 3]},
                    "analyse": true})J"));
  fs::remove(run_dir_of(archive, first) / "analysis" / "sms.json");
  prepare_sweep_dir(analysed, dir / "fifth");
  EXPECT_EQ(restore_runs(analysed, dir / "fifth", archive), 3);
  EXPECT_EQ(run_status(analysed, dir / "fifth", first), RunStatus::Pending);
  fs::remove_all(dir);
}
}  // namespace metarl
