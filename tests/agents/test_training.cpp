#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <map>
#include <sstream>

#include "agents/a2c/a2c.h"
#include "agents/predictive/vae_options.h"
#include "agents/rl2/rl2.h"
#include "agents/trainer/checkpoint.h"
#include "agents/trainer/evaluation.h"
#include "agents/trainer/trainer.h"
#include "core/config.h"
#include "core/error.h"
#include "core/files.h"
#include "envs/common/registry.h"

namespace metarl {
namespace fs = std::filesystem;

namespace {

fs::path fresh_dir(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("metarl_test_" + std::to_string(::getpid()) + "_" + name);
  fs::remove_all(d);
  return d;
}

RunConfig small_config(uint64_t seed) {
  json user = json::parse(R"({"task": "tiger_s08", "agent": {"hidden_size": 16},
                              "train": {"updates": 60, "num_envs": 8, "log_interval": 10, "checkpoint_interval": 30},
                              "eval": {"episodes": 500, "num_envs": 100}})");
  user["seed"] = seed;
  return RunConfig::from_json(user, "test");
}

// metrics.csv with the timing columns (wall_s, charts/sps) blanked out.
std::string metrics_without_timing(const fs::path& run) {
  std::ifstream in(run / "metrics.csv");
  std::string header, line, out;
  std::getline(in, header);
  std::vector<std::string> cols;
  std::stringstream hs(header);
  for (std::string c; std::getline(hs, c, ',');) cols.push_back(c);
  out = header + "\n";
  while (std::getline(in, line)) {
    std::stringstream ls(line);
    size_t i = 0;
    for (std::string v; std::getline(ls, v, ','); ++i)
      out += (cols.at(i) == "wall_s" || cols.at(i) == "charts/sps" ? std::string("-") : v) + ",";
    out += "\n";
  }
  return out;
}

}  // namespace

TEST(Training, SameSeedGivesIdenticalMetricsOtherSeedDoesNot) {
  const fs::path a = fresh_dir("det_a"), b = fresh_dir("det_b"), c = fresh_dir("det_c");
  train(small_config(3), a);
  train(small_config(3), b);
  train(small_config(4), c);
  const std::string ma = metrics_without_timing(a);
  EXPECT_GT(std::count(ma.begin(), ma.end(), '\n'), 6);  // header + 6 rows
  EXPECT_EQ(ma, metrics_without_timing(b));
  EXPECT_NE(ma, metrics_without_timing(c));
  for (const char* f : {"config.json", "metrics.csv", "train.log", "effective_coefficients.json", "provenance.json",
                        "checkpoints/untrained.pt", "checkpoints/update_30.pt", "checkpoints/final.pt"})
    EXPECT_TRUE(fs::exists(a / f)) << f;
  for (const auto& d : {a, b, c}) fs::remove_all(d);
}

// Adam ignores the loss's overall scale: at reward_scale s the run trains with beta_e / s and
// beta_V * s in raw-reward units. The Tiger defaults (s = 0.01) run at beta_e 1 and beta_V
// 0.005 against the configured 0.01 and 0.5.
TEST(Training, EffectiveCoefficientsAreWrittenBesideTheConfig) {
  const RunConfig cfg = RunConfig::from_json(
      json::parse(R"({"task": "tiger_s08", "loss": {"entropy_coef": 0.01, "entropy_coef_final": 0.002,
                     "value_coef": 0.5, "reward_scale": 0.01, "max_grad_norm": 0.5}})"),
      "test");
  const json e = effective_coefficients(cfg);
  EXPECT_DOUBLE_EQ(e["entropy_coef"]["effective"].get<double>(), 1.0);
  EXPECT_DOUBLE_EQ(e["entropy_coef_final"]["effective"].get<double>(), 0.2);
  EXPECT_DOUBLE_EQ(e["value_coef"]["effective"].get<double>(), 0.005);
  EXPECT_DOUBLE_EQ(e["max_grad_norm"]["effective"].get<double>(), 50.0);
  EXPECT_DOUBLE_EQ(e["entropy_coef"]["configured"].get<double>(), 0.01);
  // At s = 1 they are the configured ones.
  const RunConfig unscaled =
      RunConfig::from_json(json::parse(R"({"loss": {"reward_scale": 1, "entropy_coef": 0.3}})"), "t");
  EXPECT_DOUBLE_EQ(effective_coefficients(unscaled)["entropy_coef"]["effective"].get<double>(), 0.3);
  // The run directory holds them beside config.json, which stays the resolved config.
  const fs::path run = fresh_dir("effective");
  RunConfig small = small_config(1);
  small.updates = 2;
  train(small, run);
  EXPECT_EQ(load_json_file((run / "effective_coefficients.json").string()), effective_coefficients(small));
  EXPECT_EQ(load_json_file((run / "config.json").string()), small.resolved);
  std::ifstream log(run / "train.log");
  const std::string text((std::istreambuf_iterator<char>(log)), std::istreambuf_iterator<char>());
  EXPECT_NE(text.find("effective A2C coefficients"), std::string::npos);
  fs::remove_all(run);
}

// a2c.loss_mean "horizon" divides the loss by T x N instead of by the K valid steps, so the
// first update's (unclipped) gradient is the default's times K / (T N) = mean episode length / T:
// the same weights and the same first rollout, only the denominator differs.
TEST(Training, LossMeanOverTheHorizonScalesTheGradientByTheValidFraction) {
  std::map<std::string, std::map<std::string, double>> first_row;
  for (const char* mean : {"valid_steps", "horizon"}) {
    json user = json::parse(R"({"task": "tiger_s08", "agent": {"hidden_size": 16},
                                "train": {"updates": 1, "num_envs": 8, "log_interval": 1, "checkpoint_interval": 0},
                                "loss": {"max_grad_norm": 0}})");
    user["a2c"]["loss_mean"] = mean;
    const fs::path run = fresh_dir(std::string("loss_mean_") + mean);
    train(RunConfig::from_json(user, "test"), run);
    std::ifstream in(run / "metrics.csv");
    std::string header, row;
    std::getline(in, header);
    std::getline(in, row);
    std::stringstream hs(header), rs(row);
    for (std::string c, v; std::getline(hs, c, ',') && std::getline(rs, v, ',');) first_row[mean][c] = std::stod(v);
    fs::remove_all(run);
  }
  const double length = first_row["valid_steps"]["charts/episode_length"];
  ASSERT_EQ(length, first_row["horizon"]["charts/episode_length"]);
  ASSERT_LT(length, 20.0);  // some episodes ended by opening a door: the two means differ
  EXPECT_NEAR(first_row["horizon"]["losses/grad_norm"] / first_row["valid_steps"]["losses/grad_norm"], length / 20.0,
              1e-4);
  // PPO averages over its minibatches: the authors' averaging is A2C's only.
  EXPECT_THROW(
      RunConfig::from_json(json::parse(R"({"train": {"algorithm": "ppo"}, "a2c": {"loss_mean": "horizon"}})"), "test"),
      Error);
}

TEST(Training, RefusesToOverwriteARun) {
  const fs::path a = fresh_dir("overwrite");
  RunConfig cfg = small_config(1);
  cfg.updates = 2;
  train(cfg, a);
  const auto before = fs::last_write_time(a / "checkpoints" / "final.pt");
  EXPECT_THROW(train(cfg, a), Error);
  EXPECT_EQ(before, fs::last_write_time(a / "checkpoints" / "final.pt"));
  fs::remove_all(a);
}

namespace {
// The final model's parameters, for comparing two runs bit for bit.
std::vector<torch::Tensor> final_parameters(const fs::path& run, const RunConfig& cfg) {
  const auto task = make_task(cfg.task);
  RecurrentAgent net = make_agent(cfg, task->spec());
  load_checkpoint(run / "checkpoints" / "final.pt", *net, {});
  std::vector<torch::Tensor> out;
  for (const auto& p : net->parameters()) out.push_back(p.detach().clone());
  return out;
}

// hard_kill: the run dies after `stop_after` writing nothing (SIGKILL); it continues from its
// last periodic checkpoint (a replay run: the resume.pt written beside it) and the metrics
// rows written after that are dropped.
void expect_resumed_run_equals_uninterrupted(const RunConfig& cfg, int64_t stop_after, bool hard_kill) {
  const fs::path whole = fresh_dir("resume_whole"), parts = fresh_dir("resume_parts");
  train(cfg, whole);
  TrainOptions stop;
  (hard_kill ? stop.kill_after_update : stop.stop_after_update) = stop_after;
  const TrainSummary first = train(cfg, parts, stop);
  EXPECT_TRUE(first.interrupted);
  EXPECT_EQ(first.updates, stop_after);
  const bool replay = cfg.predictive() && VAEOptions::from(cfg).buffer_episodes > 0;
  EXPECT_EQ(fs::exists(parts / "checkpoints" / "resume.pt"), !hard_kill || replay);
  EXPECT_FALSE(fs::exists(parts / "checkpoints" / "final.pt"));
  TrainOptions resume;
  resume.resume = true;
  resume.build = "metarl test (commit resumer)";
  const TrainSummary second = train(cfg, parts, resume);
  EXPECT_FALSE(second.interrupted);
  EXPECT_EQ(second.updates, cfg.updates);
  EXPECT_EQ(second.resumed_from,
            hard_kill ? stop_after / cfg.checkpoint_interval * cfg.checkpoint_interval : stop_after);
  // provenance.json: one entry per start, the resume's with its build and starting update.
  const json provenance = load_json_file((parts / "provenance.json").string());
  ASSERT_EQ(provenance.size(), 2u);
  EXPECT_EQ(provenance[0]["build"], "unknown");  // this test's first start names no build
  EXPECT_EQ(provenance[0]["from_update"], 0);
  EXPECT_EQ(provenance[1]["build"], "metarl test (commit resumer)");
  EXPECT_EQ(provenance[1]["from_update"], second.resumed_from);
  EXPECT_EQ(metrics_without_timing(whole), metrics_without_timing(parts));
  const auto a = final_parameters(whole, cfg), b = final_parameters(parts, cfg);
  ASSERT_EQ(a.size(), b.size());
  for (size_t i = 0; i < a.size(); ++i) EXPECT_TRUE(torch::equal(a[i], b[i])) << "parameter " << i;
  EXPECT_FALSE(fs::exists(parts / "checkpoints" / "resume.pt"));
  EXPECT_THROW(train(cfg, parts, resume), Error);  // finished: nothing to resume
  fs::remove_all(whole);
  fs::remove_all(parts);
}
}  // namespace

TEST(Training, ResumedRunEqualsUninterruptedBitForBit) {
  // Stopped in the middle of a logging interval (update 23 of 10-update intervals).
  expect_resumed_run_equals_uninterrupted(small_config(5), 23, false);
}

// loss.normalize_rewards keeps running statistics across updates: they travel in the checkpoint.
TEST(Training, ResumedRunWithRewardNormalizationEqualsUninterrupted) {
  RunConfig cfg = small_config(8);
  json user = cfg.resolved;
  user["loss"]["normalize_rewards"] = true;
  expect_resumed_run_equals_uninterrupted(RunConfig::from_json(user, "test"), 23, false);
  user["agent"]["kind"] = "predictive";
  expect_resumed_run_equals_uninterrupted(RunConfig::from_json(user, "test"), 47, true);
}

TEST(Training, ResumeFromPeriodicCheckpointAfterAHardKill) {
  expect_resumed_run_equals_uninterrupted(small_config(6), 47, true);
}

TEST(Training, ResumedPredictiveRunWithReplayBufferEqualsUninterrupted) {
  json user = json::parse(R"({"task": "bandit", "agent": {"kind": "predictive", "rnn": "gru", "hidden_size": 16},
                              "train": {"updates": 30, "num_envs": 4, "log_interval": 7, "checkpoint_interval": 10},
                              "vae": {"buffer_episodes": 20, "batch_episodes": 6, "steps_per_update": 2},
                              "eval": {"episodes": 100, "num_envs": 50}})");
  expect_resumed_run_equals_uninterrupted(RunConfig::from_json(user, "test"), 12, false);
}

// PPO draws each update's minibatches from a stream of that update alone, so a resumed PPO
// run needs nothing more than A2C's; the predictive kind replays from the acting states.
TEST(Training, ResumedPPORunEqualsUninterruptedBitForBit) {
  json user = json::parse(R"({"task": "tiger_s08", "agent": {"hidden_size": 16},
                              "train": {"algorithm": "ppo", "updates": 30, "num_envs": 8, "log_interval": 7,
                                        "checkpoint_interval": 10},
                              "ppo": {"epochs": 3, "minibatches": 4, "value_clip": 0.2},
                              "eval": {"episodes": 100, "num_envs": 50}})");
  expect_resumed_run_equals_uninterrupted(RunConfig::from_json(user, "test"), 13, false);
  user["agent"]["kind"] = "predictive";
  user["vae"] = {{"buffer_episodes", 30}, {"batch_episodes", 6}};
  expect_resumed_run_equals_uninterrupted(RunConfig::from_json(user, "test"), 17, true);
}

namespace {
RunConfig small_replay_config() {
  json user = json::parse(R"({"task": "bandit", "agent": {"kind": "predictive", "hidden_size": 16},
                              "train": {"updates": 30, "num_envs": 4, "log_interval": 7, "checkpoint_interval": 10},
                              "vae": {"buffer_episodes": 50, "batch_episodes": 6},
                              "eval": {"episodes": 100, "num_envs": 50}})");
  return RunConfig::from_json(user, "test");
}
}  // namespace

TEST(Training, KilledReplayRunResumesFromItsPeriodicResumePointBitForBit) {
  expect_resumed_run_equals_uninterrupted(small_replay_config(), 25, true);
}

// The replay buffer is in resume.pt only: the models to evaluate stay small.
TEST(Training, OnlyTheResumePointHoldsTheReplayBuffer) {
  const RunConfig cfg = small_replay_config();
  const fs::path run = fresh_dir("replay_buffer_files");
  TrainOptions kill;
  kill.kill_after_update = 25;
  train(cfg, run, kill);
  const auto task = make_task(cfg.task);
  RecurrentAgent net = make_agent(cfg, task->spec());
  for (const char* f : {"untrained.pt", "update_10.pt", "update_20.pt"})
    EXPECT_FALSE(load_checkpoint(run / "checkpoints" / f, *net, {}).buffer.has_value()) << f;
  const TrainingState resume_point = load_checkpoint(run / "checkpoints" / "resume.pt", *net, {});
  ASSERT_TRUE(resume_point.buffer.has_value());
  EXPECT_EQ(resume_point.update, 20);
  EXPECT_EQ(resume_point.buffer->size, 50);  // 20 updates x 4 envs, capped at the capacity
  std::vector<std::string> skipped;
  EXPECT_EQ(resume_candidates(run, &skipped).front(), run / "checkpoints" / "resume.pt");  // the tie with update_20.pt
  // Without it the periodic checkpoints cannot be continued from bit for bit: each is skipped,
  // saying why, and the run starts again from untrained.pt (whose buffer is empty).
  fs::remove(run / "checkpoints" / "resume.pt");
  TrainOptions resume;
  resume.resume = true;
  EXPECT_EQ(train(cfg, run, resume).resumed_from, 0);
  const std::string log = read_file(run / "train.log");
  EXPECT_NE(log.find("update_20.pt: holds no replay buffer"), std::string::npos) << log;
  EXPECT_NE(log.find("update_10.pt: holds no replay buffer"), std::string::npos) << log;
  fs::remove_all(run);
}

// A run directory written before agent.init / agent.embed_dim / agent.policy_obs existed:
// its config.json lacks them, and it loads with the values it was trained with.
TEST(Training, RunsWrittenBeforeTheNewAgentKeysLoadAsTheyWereTrained) {
  json old = small_config(3).resolved;
  for (const char* k : {"init", "embed_dim", "policy_obs"}) old["agent"].erase(k);
  old["loss"].erase("bootstrap_truncation");
  const fs::path dir = fresh_dir("old_config");
  fs::create_directories(dir);
  { std::ofstream(dir / "config.json") << old.dump(2); }
  const RunConfig cfg = RunConfig::from_json(load_saved_config((dir / "config.json").string()), "old");
  EXPECT_EQ(cfg.init, "torch");
  EXPECT_EQ(cfg.embed_dim, 0);
  EXPECT_FALSE(cfg.policy_obs);
  // ... so its network has the old shape: no embedding parameters.
  const auto task = make_task(cfg.task);
  for (const auto& p : make_agent(cfg, task->spec())->named_parameters())
    EXPECT_EQ(p.key().find("embedding"), std::string::npos) << p.key();
  fs::remove_all(dir);
}

// A newest checkpoint cut short (a full disk before the seal existed, a damaged file) is
// skipped with a warning and the run continues from the one before, still bit for bit.
TEST(Training, ResumeSkipsAnUnreadableNewestCheckpoint) {
  RunConfig cfg = small_config(8);
  cfg.checkpoint_interval = 10;
  const fs::path whole = fresh_dir("skip_whole"), parts = fresh_dir("skip_parts");
  train(cfg, whole);
  TrainOptions kill;
  kill.kill_after_update = 47;
  train(cfg, parts, kill);
  const fs::path newest = parts / "checkpoints" / "update_40.pt";
  const std::string bytes = read_file(newest);
  write_file_atomic(newest, bytes.substr(0, bytes.size() / 2));
  TrainOptions resume;
  resume.resume = true;
  const TrainSummary s = train(cfg, parts, resume);
  EXPECT_EQ(s.resumed_from, 30);
  EXPECT_EQ(metrics_without_timing(whole), metrics_without_timing(parts));
  EXPECT_NE(read_file(parts / "train.log").find("skipped a checkpoint: checkpoint " + newest.string()),
            std::string::npos);
  fs::remove_all(whole);
  fs::remove_all(parts);
}

// A diverging run stops at the first non-finite loss, naming the update, before the step:
// the checkpoints it leaves hold finite weights, and eval refuses a non-finite model.
TEST(Training, DivergenceStopsTheRunAndKeepsTheLastCheckpointFinite) {
  const fs::path dir = fresh_dir("diverge");
  json user = json::parse(R"({"task": "tiger_s08", "agent": {"hidden_size": 16},
                              "train": {"updates": 60, "num_envs": 8, "lr": 1.0},
                              "loss": {"max_grad_norm": 0, "reward_scale": 1e300}})");
  const RunConfig cfg = RunConfig::from_json(user, "test");
  try {
    train(cfg, dir);
    FAIL() << "a NaN loss trained on";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("training diverged at update 1: the A2C loss is NaN"), std::string::npos)
        << e.what();
  }
  EXPECT_FALSE(fs::exists(dir / "checkpoints" / "final.pt"));
  const auto task = make_task(cfg.task);
  RecurrentAgent net = make_agent(cfg, task->spec());
  const fs::path untrained = dir / "checkpoints" / "untrained.pt";
  const TrainingState st = load_checkpoint(untrained, *net, {});
  EXPECT_NO_THROW(require_checkpoint_of(untrained, st, cfg.resolved, *net));
  // The same checkpoint with a NaN weight: eval refuses it.
  {
    torch::NoGradGuard no_grad;
    net->parameters()[0].view(-1)[0] = std::numeric_limits<float>::quiet_NaN();
  }
  save_checkpoint(dir / "checkpoints" / "final.pt", *net, {}, st);
  EvalRequest req;
  req.run_dir = dir;
  try {
    run_evaluation(req);
    ADD_FAILURE() << "a NaN model was evaluated";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("is not finite (the run diverged)"), std::string::npos) << e.what();
  }
  fs::remove_all(dir);
}

// A checkpoint records the run it belongs to: eval refuses another task's weights even when
// every shape fits (tiger_s08 and tiger_d07 share them), naming both.
TEST(Training, EvalRefusesACheckpointOfAnotherTask) {
  const fs::path a = fresh_dir("foreign_a"), b = fresh_dir("foreign_b");
  RunConfig ca = small_config(1), cb = small_config(1);
  ca.updates = cb.updates = 2;
  json user = cb.resolved;
  user["task"] = "tiger_d07";
  cb = RunConfig::from_json(user, "test");
  train(ca, a);
  train(cb, b);
  fs::copy_file(a / "checkpoints" / "final.pt", b / "checkpoints" / "final.pt", fs::copy_options::overwrite_existing);
  EvalRequest req;
  req.run_dir = b;
  try {
    run_evaluation(req);
    ADD_FAILURE() << "another task's checkpoint was evaluated";
  } catch (const Error& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("written by a run of \"tiger_s08\""), std::string::npos) << what;
    EXPECT_NE(what.find("this run is \"tiger_d07\""), std::string::npos) << what;
  }
  fs::remove_all(a);
  fs::remove_all(b);
}

TEST(Training, ANewRunRefusesADirectoryHoldingOtherFiles) {
  const fs::path dir = fresh_dir("not_empty");
  fs::create_directories(dir / "checkpoints");
  write_file_atomic(dir / "checkpoints" / "update_7.pt", "stale");
  write_file_atomic(dir / "metrics.csv", "old");
  EXPECT_THROW(train(small_config(1), dir), Error);
  EXPECT_EQ(read_file(dir / "metrics.csv"), "old");
  fs::remove_all(dir);
}

// train.num_envs = 1,000,000 used to die inside LibTorch; the estimate refuses it before the
// run writes anything.
TEST(Training, ARunPastTheMemoryLimitIsRefusedBeforeItWritesAnything) {
  const fs::path dir = fresh_dir("too_big");
  RunConfig cfg = small_config(1);
  cfg.num_envs = 1000000;
  const ResourceEstimate e = training_memory(cfg, make_task(cfg.task)->spec());
  EXPECT_GT(e.bytes, 5e10);  // 10^6 envs x 20 steps x ~500 floats (16 units) x 4 bytes, twice
  EXPECT_LT(training_memory(small_config(1), make_task(cfg.task)->spec()).bytes, 1e8);
  try {
    train(cfg, dir);
    ADD_FAILURE() << "a run of 10^6 envs started";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("1000000 envs x 20 steps an update"), std::string::npos) << e.what();
  }
  EXPECT_TRUE(fs::is_empty(dir));
  fs::remove_all(dir);
}

TEST(Training, ResumeRefusesAnotherConfigOrAnEmptyDirectory) {
  const fs::path a = fresh_dir("resume_errors");
  TrainOptions resume;
  resume.resume = true;
  EXPECT_THROW(train(small_config(1), a, resume), Error);  // no run there
  TrainOptions stop;
  stop.stop_after_update = 5;
  train(small_config(1), a, stop);
  EXPECT_THROW(train(small_config(2), a, resume), Error);  // another seed: another config
  fs::remove_all(a);
}

TEST(Training, InitCheckpointStartsFromAnotherRunsWeights) {
  const fs::path a = fresh_dir("init_from"), b = fresh_dir("init_to");
  RunConfig first = small_config(1);
  first.updates = 20;
  train(first, a);
  json user = first.resolved;
  user["train"]["init_checkpoint"] = (a / "checkpoints" / "final.pt").string();
  user["task"] = "tiger_s07";  // another task of the same shape: transfer
  const RunConfig second = RunConfig::from_json(user, "test");
  train(second, b);
  const auto task = make_task(second.task);
  RecurrentAgent start = make_agent(second, task->spec());
  const TrainingState st = load_checkpoint(b / "checkpoints" / "untrained.pt", *start, {});
  EXPECT_EQ(st.update, 0);  // counters start afresh
  const auto from = final_parameters(a, first);
  const auto params = start->parameters();
  ASSERT_EQ(from.size(), params.size());
  for (size_t i = 0; i < from.size(); ++i) EXPECT_TRUE(torch::equal(from[i], params[i])) << "parameter " << i;
  user["train"]["init_checkpoint"] = (a / "nosuch.pt").string();
  try {
    train(RunConfig::from_json(user, "cfg.json"), fresh_dir("init_missing"));
    FAIL() << "a missing init checkpoint was accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("train.init_checkpoint"), std::string::npos) << e.what();
  }
  fs::remove_all(a);
  fs::remove_all(b);
  fs::remove_all(fresh_dir("init_missing"));
}

TEST(Training, ACheckpointIsNamedByItsUpdate) {
  const RunConfig cfg = small_config(3);  // 60 updates, a checkpoint every 30
  const fs::path dir = fresh_dir("named_checkpoints");
  train(cfg, dir);
  EXPECT_EQ(resolve_checkpoint(dir, "update_30"), dir / "checkpoints" / "update_30.pt");
  EXPECT_EQ(resolve_checkpoint(dir, "final"), dir / "checkpoints" / "final.pt");
  EXPECT_EQ(resolve_checkpoint(dir, "some/file.pt"), fs::path("some/file.pt"));  // a path, as given
  try {
    resolve_checkpoint(dir, "update_31");
    ADD_FAILURE() << "update_31 does not exist";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("has no checkpoint 'update_31' (it has: final, untrained, update_30)"),
              std::string::npos)
        << e.what();
  }
  fs::remove_all(dir);
}

TEST(Training, EvalOfFinalCheckpointIsReproducibleAndComplete) {
  const fs::path a = fresh_dir("eval");
  train(small_config(2), a);
  EvalRequest req;
  req.run_dir = a;
  fs::path written;
  const json r1 = run_evaluation(req, &written);
  EXPECT_EQ(written, a / "eval.json");
  const json r2 = run_evaluation(req);
  EXPECT_EQ(r1.dump(), r2.dump());
  for (const char* k :
       {"task", "agent", "checkpoint", "episodes", "return_mean", "return_sem", "greedy_return_mean",
        "discounted_return_mean", "bayes_return", "bayes_value", "random_return", "normalized_score", "solved"})
    EXPECT_TRUE(r1.contains(k)) << k;
  EXPECT_EQ(r1["episodes"].get<int64_t>(), 500);
  EXPECT_EQ(r1["task"], "tiger_s08");
  req.checkpoint = "untrained";
  const json u = run_evaluation(req, &written);
  EXPECT_EQ(written, a / "eval_untrained.json");
  EXPECT_EQ(u["checkpoint_update"].get<int64_t>(), 0);
  fs::remove_all(a);
}

TEST(Training, BayesAgentScoresOne) {
  EvalRequest req;
  req.reference_agent = "bayes";
  req.task = "tiger_s08";
  req.episodes = 20000;
  const json r = run_evaluation(req);
  EXPECT_NEAR(r["normalized_score"].get<double>(), 1.0, 3 * r["normalized_score_sem"].get<double>() + 1e-12);
  EXPECT_TRUE(r["solved"].get<bool>());
}

namespace {
// A 16-unit RL² net for Tiger-sized inputs (6) and actions (3).
RL2Net small_rl2(bool gru, uint64_t seed) {
  torch::manual_seed(seed);
  RL2Options o;
  o.input_dim = 6;
  o.num_actions = 3;
  o.hidden_size = 16;
  o.cell = gru ? Cell::Gru : Cell::Rnn;
  return RL2Net(o);
}
}  // namespace

TEST(RL2, SequenceForwardEqualsStepByStep) {
  for (bool gru : {false, true}) {
    RL2Net net = small_rl2(gru, 0);
    const torch::Tensor x = torch::randn({7, 4, 6});
    const AgentOutput whole = net->forward(x, net->initial_state(4));
    torch::Tensor h = net->initial_state(4);
    for (int t = 0; t < 7; ++t) {
      const AgentOutput step = net->forward(x.narrow(0, t, 1), h);
      h = step.h_last;
      EXPECT_TRUE(torch::allclose(step.logits[0], whole.logits[t], 1e-5, 1e-6));
      EXPECT_TRUE(torch::allclose(step.values[0], whole.values[t], 1e-5, 1e-6));
    }
  }
}

// The update replays whole episodes through the fused RNN; the loss and every gradient must
// be those of the same episodes stepped one input at a time (what acting computes).
TEST(RL2, ReplayedLossAndGradientsEqualStepByStep) {
  for (bool gru : {false, true}) {
    RL2Net net = small_rl2(gru, 1);
    const int T = 6, N = 5;
    const torch::Tensor x = torch::randn({T, N, 6});
    const torch::Tensor actions = torch::randint(0, 3, {T, N}, torch::kInt64);
    const torch::Tensor returns = torch::randn({T, N});
    torch::Tensor mask = torch::ones({T, N});
    mask.narrow(0, 4, 2).narrow(1, 0, 2).zero_();  // two episodes end after 4 steps
    auto loss_of = [&](const torch::Tensor& logits, const torch::Tensor& values) {
      return a2c_loss(logits, values, actions, returns, mask, 0.5, 0.01, torch::Tensor()).total;
    };
    auto grads = [&](const torch::Tensor& loss) {
      net->zero_grad();
      loss.backward();
      std::vector<torch::Tensor> g;
      for (const auto& p : net->parameters()) g.push_back(p.grad().clone());
      return g;
    };
    const AgentOutput whole = net->forward(x, net->initial_state(N));
    const torch::Tensor replayed = loss_of(whole.logits, whole.values);
    const auto g_replayed = grads(replayed);
    std::vector<torch::Tensor> logits, values;
    torch::Tensor h = net->initial_state(N);
    for (int t = 0; t < T; ++t) {
      const AgentOutput step = net->forward(x.narrow(0, t, 1), h);
      h = step.h_last;
      logits.push_back(step.logits);
      values.push_back(step.values);
    }
    const torch::Tensor stepped = loss_of(torch::cat(logits), torch::cat(values));
    const auto g_stepped = grads(stepped);
    EXPECT_NEAR(replayed.item<double>(), stepped.item<double>(), 1e-6);
    for (size_t i = 0; i < g_replayed.size(); ++i)
      EXPECT_TRUE(torch::allclose(g_replayed[i], g_stepped[i], 1e-4, 1e-6)) << "parameter " << i << " gru " << gru;
  }
}

}  // namespace metarl

namespace metarl {

TEST(Training, EveryVariantTrainsAndEvaluates) {
  // A few updates on every registered variant, discrete and continuous: the whole
  // train -> checkpoint -> load -> evaluate path runs, and the comparison fields exist.
  for (const auto& v : task_variants()) {
    json user = json::parse(R"({"agent": {"hidden_size": 8}, "train": {"updates": 2, "num_envs": 2, "log_interval": 1},
                                "eval": {"episodes": 20, "num_envs": 10}})");
    user["task"] = v.id;
    const fs::path dir = fs::temp_directory_path() / ("metarl_test_" + std::to_string(::getpid()) + "_" + v.id);
    fs::remove_all(dir);
    train(RunConfig::from_json(user, "test"), dir);
    EvalRequest req;
    req.run_dir = dir;
    const json r = run_evaluation(req);
    EXPECT_EQ(r["task"], v.id);
    EXPECT_TRUE(std::isfinite(r["return_mean"].get<double>())) << v.id;
    EXPECT_TRUE(r["solved"].is_boolean()) << v.id;
    fs::remove_all(dir);
  }
}

}  // namespace metarl

namespace metarl {

// Every shipped config resolves against the schema, and each variant has a config per agent
// kind whose agent.kind is its file name.
TEST(Configs, EveryShippedConfigResolvesAndNamesItsKind) {
  const fs::path root = fs::path(METARL_SOURCE_DIR) / "configs";
  int checked = 0;
  for (const auto& v : task_variants()) {
    for (const fs::path& dir : {root / v.id, root / "paper" / v.id}) {
      for (const char* kind : {"rl2", "predictive", "no_kl", "joint_rl"}) {
        const fs::path path = dir / (std::string(kind) + ".json");
        ASSERT_TRUE(fs::exists(path)) << path;
        const RunConfig c = RunConfig::from_json(load_json_file(path.string()), path.string());
        EXPECT_EQ(c.agent_kind, kind) << path;
        EXPECT_EQ(make_task(c.task)->spec().id, make_task(v.id)->spec().id) << path;
        ++checked;
      }
    }
  }
  EXPECT_EQ(checked, static_cast<int>(task_variants().size()) * 8);
}

// Each variant's PPO configs train the same kind for the same env steps as its A2C config.
TEST(Configs, EachVariantHasPPOConfigsAtTheA2CConfigsEnvSteps) {
  const fs::path root = fs::path(METARL_SOURCE_DIR) / "configs";
  for (const auto& v : task_variants()) {
    for (const std::string kind : {"rl2", "predictive"}) {
      const fs::path a2c_path = root / v.id / (kind + ".json"), ppo_path = root / v.id / (kind + "_ppo.json");
      ASSERT_TRUE(fs::exists(ppo_path)) << ppo_path;
      const RunConfig a2c = RunConfig::from_json(load_json_file(a2c_path.string()), a2c_path.string());
      const RunConfig ppo = RunConfig::from_json(load_json_file(ppo_path.string()), ppo_path.string());
      EXPECT_EQ(ppo.algorithm, "ppo") << ppo_path;
      EXPECT_EQ(ppo.agent_kind, kind) << ppo_path;
      EXPECT_EQ(ppo.updates * ppo.num_envs, a2c.updates * a2c.num_envs) << ppo_path;
      EXPECT_EQ(ppo.task, a2c.task) << ppo_path;
    }
  }
}

// ---- Runs written by the code before the packed update (tests/data/before_packed) ----
namespace {

fs::path before_packed(const std::string& run) {
  return fs::path(METARL_SOURCE_DIR) / "tests/data/before_packed" / run;
}

using Table = std::vector<std::map<std::string, double>>;
Table read_metrics(const fs::path& csv) {
  std::ifstream in(csv);
  std::string header, line;
  std::getline(in, header);
  std::vector<std::string> cols;
  std::stringstream hs(header);
  for (std::string c; std::getline(hs, c, ',');) cols.push_back(c);
  Table rows;
  while (std::getline(in, line)) {
    std::stringstream ls(line);
    std::map<std::string, double> row;
    size_t i = 0;
    for (std::string v; std::getline(ls, v, ','); ++i) row[cols.at(i)] = std::stod(v);
    rows.push_back(row);
  }
  return rows;
}

// Same steps (so the same actions were sampled), losses within a relative 1e-4: the packed
// update sums the same float32 terms in another order (~1e-7 relative per reduction) and
// Adam's normalized steps carry that into the weights; measured, the largest relative
// deviation over these 40 updates is ~1e-6. A misaligned Adam moment or a wrong gradient
// moves the losses by percents within a few updates.
// `continuous`: box actions are the network's mean plus noise, so another BLAS's last bits
// move the returns too (by as little as the losses); discrete actions flip only when a
// sampled uniform lands within ~1e-7 of a probability, so their returns must be equal.
void expect_metrics_close(const Table& now, const Table& before, size_t from_row = 0, bool continuous = false) {
  ASSERT_EQ(now.size(), before.size());
  double worst = 0;
  for (size_t r = from_row; r < now.size(); ++r) {
    EXPECT_EQ(now[r].at("env_steps"), before[r].at("env_steps")) << "row " << r;
    if (continuous)
      EXPECT_NEAR(now[r].at("charts/episode_return"), before[r].at("charts/episode_return"),
                  1e-4 * std::abs(before[r].at("charts/episode_return")))
          << "row " << r;
    else
      EXPECT_DOUBLE_EQ(now[r].at("charts/episode_return"), before[r].at("charts/episode_return")) << "row " << r;
    for (const auto& [name, value] : before[r]) {
      if (name.rfind("losses/", 0) != 0) continue;
      const double d = std::abs(now[r].at(name) - value) / std::max(1e-2, std::abs(value));
      worst = std::max(worst, d);
      EXPECT_LT(d, 1e-4) << name << " row " << r << ": " << now[r].at(name) << " vs " << value;
    }
  }
  std::printf("largest relative loss deviation from the recorded run: %.2e\n", worst);
}

RunConfig saved_config(const fs::path& run) {
  return RunConfig::from_json(load_saved_config((run / "config.json").string()), (run / "config.json").string());
}

}  // namespace

TEST(BeforePacked, ShortRunsTrainAsBefore) {
  for (const char* name : {"rl2", "pred", "replay"}) {
    SCOPED_TRACE(name);
    const fs::path dir = fresh_dir(std::string("before_packed_") + name);
    train(saved_config(before_packed(name)), dir);
    expect_metrics_close(read_metrics(dir / "metrics.csv"), read_metrics(before_packed(name) / "metrics.csv"));
    fs::remove_all(dir);
  }
}

// Same parameter names, shapes and registration order: the old checkpoint's Adam moments
// land on the same parameters, and the resumed run continues as the old one did.
TEST(BeforePacked, OldCheckpointsResumeAndContinueAsBefore) {
  for (const char* name : {"rl2", "pred"}) {
    SCOPED_TRACE(name);
    const fs::path dir = fresh_dir(std::string("before_packed_resume_") + name);
    fs::create_directories(dir / "checkpoints");
    for (const char* f : {"config.json", "metrics.csv", "checkpoints/update_20.pt"})
      fs::copy_file(before_packed(name) / f, dir / f);
    TrainOptions resume;
    resume.resume = true;
    const TrainSummary s = train(saved_config(dir), dir, resume);
    EXPECT_EQ(s.resumed_from, 20);
    EXPECT_EQ(s.updates, 40);
    expect_metrics_close(read_metrics(dir / "metrics.csv"), read_metrics(before_packed(name) / "metrics.csv"), 4);
    fs::remove_all(dir);
  }
}

// ---- Runs written by the trainer before its split into parts (tests/data/before_split) ----
// The split must not change a computation. Tolerance as for the packed update above
// (relative 1e-4 on every loss, equal env steps; returns equal, or within 1e-4 for box
// actions): measured on the recording machine the deviation is 0; another CPU's OpenBLAS
// kernels sum in another order (~1e-7 relative per reduction), which 40 Adam updates carry
// to ~1e-6, while a changed computation (a lost gradient term, a moved RNG draw) moves the
// losses by percents within a few updates.
TEST(BeforeSplit, ShortRunsTrainAsBefore) {
  for (const char* name : {"rl2", "pred", "joint", "replay", "cart", "cart_pred"}) {
    SCOPED_TRACE(name);
    const fs::path recorded = fs::path(METARL_SOURCE_DIR) / "tests/data/before_split" / name;
    const fs::path dir = fresh_dir(std::string("before_split_") + name);
    const RunConfig cfg = saved_config(recorded);
    train(cfg, dir);
    const bool continuous = !make_task(cfg.task)->spec().action.discrete;
    expect_metrics_close(read_metrics(dir / "metrics.csv"), read_metrics(recorded / "metrics.csv"), 0, continuous);
    fs::remove_all(dir);
  }
}

}  // namespace metarl

// ---- A resumed run continues the run its checkpoint was trained as ----

namespace metarl {
namespace {

fs::path stopped_run(const std::string& name, int64_t after) {
  const fs::path dir = fresh_dir(name);
  TrainOptions stop;
  stop.stop_after_update = after;
  train(small_config(1), dir, stop);
  return dir;
}

void edit_config(const fs::path& run, const std::string& section, const std::string& key, const json& value) {
  json saved = load_json_file((run / "config.json").string());
  if (section.empty())
    saved[key] = value;
  else
    saved[section][key] = value;
  write_file_atomic(run / "config.json", saved.dump(2));
}

std::string resume_error(const fs::path& run) {
  TrainOptions resume;
  resume.resume = true;
  try {
    train(saved_config(run), run, resume);
  } catch (const Error& e) {
    return e.what();
  }
  return "resumed";
}

}  // namespace

TEST(Resume, AConfigEditedSinceTheCheckpointIsRefusedNamingTheKeysUnlessAllowed) {
  const fs::path run = stopped_run("resume_edited", 23);
  edit_config(run, "train", "lr", 0.01);
  edit_config(run, "", "seed", 7);
  const std::string refused = resume_error(run);
  EXPECT_NE(refused.find("its config.json differs from the config checkpoint"), std::string::npos) << refused;
  EXPECT_NE(refused.find("train.lr: 0.0007 -> 0.01"), std::string::npos) << refused;
  EXPECT_NE(refused.find("seed: 1 -> 7"), std::string::npos) << refused;
  EXPECT_NE(refused.find("--allow-config-change"), std::string::npos) << refused;
  // Extending the run is not an edit: train.updates is outside the comparison.
  edit_config(run, "train", "lr", 0.0007);
  edit_config(run, "", "seed", 1);
  edit_config(run, "train", "updates", 70);
  TrainOptions stop;
  stop.resume = true;
  stop.stop_after_update = 40;
  EXPECT_TRUE(train(saved_config(run), run, stop).interrupted);
  // Asked for, an edit is continued with, and the log names it.
  edit_config(run, "loss", "entropy_coef", 0.05);
  TrainOptions allowed;
  allowed.resume = true;
  allowed.allow_config_change = true;
  const TrainSummary s = train(saved_config(run), run, allowed);
  EXPECT_EQ(s.updates, 70);
  std::ifstream log(run / "train.log");
  const std::string text((std::istreambuf_iterator<char>(log)), std::istreambuf_iterator<char>());
  EXPECT_NE(text.find("loss.entropy_coef: 0.01 -> 0.05"), std::string::npos);
  fs::remove_all(run);
}

TEST(Resume, LostMetricsRowsAreRefusedAndRowsAfterTheCheckpointDropped) {
  const fs::path run = stopped_run("resume_metrics", 23);  // rows at 10 and 20, resume point 23
  const std::string kept = read_file(run / "metrics.csv");
  auto lines = [&](const std::string& text) {
    std::vector<std::string> out;
    std::istringstream in(text);
    for (std::string l; std::getline(in, l);) out.push_back(l);
    return out;
  };
  const std::vector<std::string> rows = lines(kept);
  ASSERT_EQ(rows.size(), 3u);
  write_file_atomic(run / "metrics.csv", rows[0] + "\n" + rows[2] + "\n");  // update 10's row lost
  EXPECT_NE(resume_error(run).find("holds no row for update 10 (one every 10 updates up to the checkpoint's 23)"),
            std::string::npos)
      << resume_error(run);
  write_file_atomic(run / "metrics.csv", rows[0] + "\n" + rows[1] + "\n");  // truncated after update 10
  EXPECT_NE(resume_error(run).find("holds no row for update 20"), std::string::npos) << resume_error(run);
  write_file_atomic(run / "metrics.csv",
                    rows[0] + "\n" + rows[1].substr(0, rows[1].size() / 2) + "\n" + rows[2] + "\n");
  EXPECT_NE(resume_error(run).find("line 2 is damaged"), std::string::npos) << resume_error(run);
  // A row after the checkpoint's update (written before a kill) is dropped, with a word.
  std::string later = rows[2];
  later.replace(0, later.find(','), "30");
  write_file_atomic(run / "metrics.csv", kept + later + "\n");
  EXPECT_EQ(resume_error(run), "resumed");
  std::ifstream log(run / "train.log");
  const std::string text((std::istreambuf_iterator<char>(log)), std::istreambuf_iterator<char>());
  EXPECT_NE(text.find("metrics.csv: dropped 1 row(s) written after update 23"), std::string::npos);
  EXPECT_EQ(lines(read_file(run / "metrics.csv")).size(), 7u);  // the header and updates 10 ... 60
  fs::remove_all(run);
}

}  // namespace metarl

// ---- A run written before checkpoints recorded a config digest (tests/data/before_digest) ----

namespace metarl {
namespace {
// A fresh copy of a recorded run (tests/data/before_*): its config, metrics and the checkpoint at update 20.
fs::path copy_of_recorded_run(const fs::path& recorded, const std::string& name) {
  const fs::path dir = fresh_dir(name);
  fs::create_directories(dir / "checkpoints");
  for (const char* f : {"config.json", "metrics.csv", "checkpoints/update_20.pt"}) fs::copy_file(recorded / f, dir / f);
  return dir;
}
}  // namespace

TEST(BeforeDigest, ACheckpointWithoutADigestResumesAsBefore) {
  const fs::path recorded = fs::path(METARL_SOURCE_DIR) / "tests/data/before_digest/rl2";
  for (const bool edited : {false, true}) {
    SCOPED_TRACE(edited ? "config.json edited" : "as written");
    const fs::path dir = copy_of_recorded_run(recorded, std::string("before_digest_") + (edited ? "edited" : "plain"));
    EXPECT_TRUE(checkpoint_config(dir / "checkpoints/update_20.pt").second.empty());  // no digest in it
    if (edited) edit_config(dir, "a2c", "entropy_coef", 0.02);  // not compared: nothing to compare with
    TrainOptions resume;
    resume.resume = true;
    const TrainSummary s = train(saved_config(dir), dir, resume);
    EXPECT_EQ(s.resumed_from, 20);
    EXPECT_EQ(s.updates, 40);
    if (!edited) expect_metrics_close(read_metrics(dir / "metrics.csv"), read_metrics(recorded / "metrics.csv"), 4);
    std::ifstream log(dir / "train.log");
    const std::string text((std::istreambuf_iterator<char>(log)), std::istreambuf_iterator<char>());
    EXPECT_NE(text.find("metrics.csv: dropped 4 row(s) written after update 20"), std::string::npos);
    // Its new checkpoints carry the digest: the next resume compares.
    EXPECT_FALSE(checkpoint_config(dir / "checkpoints/final.pt").second.empty());
    fs::remove_all(dir);
  }
}

}  // namespace metarl

// ---- A run written before the shared coefficients were named loss.* (tests/data/before_loss_names) ----

namespace metarl {

TEST(BeforeLossNames, ARunWithTheFormerNamesResumesUnderTheNewOnes) {
  const fs::path recorded = fs::path(METARL_SOURCE_DIR) / "tests/data/before_loss_names/rl2";
  // Its checkpoint's digest is over the former names (a2c.entropy_coef, ...): it matches the
  // config read under the current ones, though not their own digest.
  const std::string digest = checkpoint_config(recorded / "checkpoints/update_20.pt").second;
  const json canonical = canonical_config(load_saved_config((recorded / "config.json").string()), "recorded");
  EXPECT_EQ(canonical["loss"]["entropy_coef_final"], 0);
  EXPECT_FALSE(canonical["a2c"].contains("entropy_coef"));
  ASSERT_FALSE(digest.empty());
  EXPECT_NE(config_digest(canonical), digest);
  EXPECT_TRUE(digest_matches(digest, canonical));
  for (const bool edited : {false, true}) {
    SCOPED_TRACE(edited ? "config.json edited" : "as written");
    const fs::path dir =
        copy_of_recorded_run(recorded, std::string("before_loss_names_") + (edited ? "edited" : "plain"));
    if (edited) {  // an edit under the former name is an edit of the key under its current one
      edit_config(dir, "a2c", "entropy_coef", 0.02);
      const std::string refused = resume_error(dir);
      EXPECT_NE(refused.find("loss.entropy_coef: 0.01 -> 0.02"), std::string::npos) << refused;
    } else {
      TrainOptions resume;
      resume.resume = true;
      const TrainSummary s = train(saved_config(dir), dir, resume);
      EXPECT_EQ(s.resumed_from, 20);
      EXPECT_EQ(s.updates, 40);
      expect_metrics_close(read_metrics(dir / "metrics.csv"), read_metrics(recorded / "metrics.csv"), 4);
    }
    fs::remove_all(dir);
  }
}

// A user's config under the former names trains as under the current ones, and train.log says so.
TEST(BeforeLossNames, AConfigWithTheFormerNamesTrainsWithADeprecationLine) {
  json user = json::parse(R"({"task": "tiger_s08", "agent": {"hidden_size": 8},
                              "train": {"updates": 3, "num_envs": 2, "checkpoint_interval": 0},
                              "a2c": {"entropy_coef": 0.2, "loss_mean": "horizon"}})");
  const RunConfig c = RunConfig::from_json(user, "old.json");
  EXPECT_DOUBLE_EQ(c.entropy_coef, 0.2);
  EXPECT_EQ(c.resolved["loss"]["entropy_coef"], 0.2);
  EXPECT_EQ(c.resolved["a2c"], json({{"loss_mean", "horizon"}}));
  const fs::path run = fresh_dir("former_names");
  train(c, run);
  std::ifstream log(run / "train.log");
  const std::string text((std::istreambuf_iterator<char>(log)), std::istreambuf_iterator<char>());
  EXPECT_NE(text.find("old.json: key 'a2c.entropy_coef' is deprecated, it is now 'loss.entropy_coef'"),
            std::string::npos)
      << text;
  // The run directory holds the config under the current names.
  EXPECT_EQ(load_json_file((run / "config.json").string())["loss"]["entropy_coef"], 0.2);
  user["loss"]["entropy_coef"] = 0.1;
  EXPECT_THROW(RunConfig::from_json(user, "both.json"), Error);
  fs::remove_all(run);
}

}  // namespace metarl
