#include "agents/trainer/trainer.h"

#include <spdlog/sinks/basic_file_sink.h>
#include <spdlog/sinks/stdout_sinks.h>
#include <spdlog/spdlog.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cinttypes>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <optional>

#include "agents/algorithms/algorithm.h"
#include "agents/kinds/agent_kind.h"
#include "agents/policy/agent_policy.h"
#include "agents/predictive/vae_options.h"
#include "agents/trainer/checkpoint.h"
#include "agents/trainer/metrics.h"
#include "agents/trainer/reward_normalizer.h"
#include "agents/trainer/rollout.h"
#include "core/error.h"
#include "core/files.h"
#include "core/resources.h"
#include "core/run_lock.h"
#include "envs/common/registry.h"

namespace metarl {
namespace fs = std::filesystem;

namespace {

std::string format_duration(double seconds) {
  if (!(seconds >= 0) || seconds > 1e7) return "?";
  const int s = static_cast<int>(seconds + 0.5);
  char buf[32];
  if (s >= 3600)
    std::snprintf(buf, sizeof buf, "%dh%02dm", s / 3600, (s / 60) % 60);
  else
    std::snprintf(buf, sizeof buf, "%dm%02ds", s / 60, s % 60);
  return buf;
}

std::shared_ptr<spdlog::logger> make_train_logger(const fs::path& log_path, bool terminal) {
  auto file_sink = std::make_shared<spdlog::sinks::basic_file_sink_mt>(log_path.string(), false);
  std::vector<spdlog::sink_ptr> sinks{file_sink};
  // On a terminal the live progress line replaces per-interval log lines on stderr.
  if (!terminal) sinks.push_back(std::make_shared<spdlog::sinks::stderr_sink_mt>());
  auto logger = std::make_shared<spdlog::logger>("train", sinks.begin(), sinks.end());
  logger->set_pattern("[%Y-%m-%d %H:%M:%S.%e] %v");
  logger->flush_on(spdlog::level::info);
  return logger;
}

}  // namespace

// Divergence stops the run before the bad step reaches the weights, so every checkpoint
// already written stays a finite model.
void require_finite(double value, const char* what, int64_t update, const std::string& last_checkpoint) {
  if (std::isfinite(value)) return;
  throw Error("training diverged at update " + std::to_string(update) + ": " + what + " is " +
              (std::isnan(value) ? "NaN" : "infinite") + "; stopped before the step, so the last checkpoint, " +
              last_checkpoint +
              ", holds finite weights (lower train.lr or loss.reward_scale, or set loss.max_grad_norm > 0)");
}

ResourceEstimate training_memory(const RunConfig& c, const TaskSpec& spec) {
  const double T = spec.horizon, D = spec.input_dim(), H = c.hidden_size, A = spec.action.input_width();
  // Floats per env step of an update: the rollout (inputs, states, rewards, actions,
  // returns) and its packed copies, then the forward's activations and their gradients
  // (embeddings, recurrence, bottleneck, policy MLP, heads), and the VAE's where it trains on
  // the rollout. A factor 2 for the allocator's slack and temporaries.
  double per_step = 2 * (D + H) + 4 + 3 * (3 * c.embed_dim + 4 * H + c.bottleneck + 2 * c.mlp_hidden + A + 2);
  const VAEOptions v = c.predictive() ? VAEOptions::from(c) : VAEOptions{};
  const double vae_per_step = c.predictive() ? 3 * (2 * c.decoder_hidden + 4 * c.bottleneck + D + 2) : 0;
  double steps = T * c.num_envs, bytes = 2 * 4 * steps * (per_step + (v.buffer_episodes > 0 ? 0 : vae_per_step));
  if (v.buffer_episodes > 0) {
    bytes += 4.0 * v.buffer_episodes * (T + 1) * D + 8.0 * v.buffer_episodes;  // the replay buffer
    bytes += 2 * 4 * T * v.batch_episodes * (3 * (3 * c.embed_dim + 4 * H + c.bottleneck) + vae_per_step);
  }
  char detail[160];
  std::snprintf(detail, sizeof detail, "%d envs x %d steps an update, %.0f floats a step%s", c.num_envs, spec.horizon,
                per_step, v.buffer_episodes > 0 ? ", and the replay buffer" : "");
  return {bytes, 0, detail};
}

std::vector<fs::path> resume_candidates(const fs::path& run_dir, std::vector<std::string>* skipped) {
  const fs::path dir = run_dir / "checkpoints";
  if (fs::exists(dir / "final.pt"))
    throw Error("run " + run_dir.string() + " has finished (checkpoints/final.pt exists): nothing to resume");
  std::vector<std::pair<int64_t, fs::path>> found;  // (2 * update + is resume.pt, path)
  if (fs::is_directory(dir)) {
    for (const auto& entry : fs::directory_iterator(dir)) {
      const std::string name = entry.path().filename().string();
      // Periodic and untrained checkpoints carry their update in the name; only resume.pt's
      // must be read from the file.
      int64_t u = -1;
      if (name == "resume.pt") {
        try {
          u = checkpoint_update(entry.path());
        } catch (const Error& e) {
          skipped->push_back(e.what());
          continue;
        }
      } else if (name == "untrained.pt") {
        u = 0;
      } else if (entry.path().extension() != ".pt" || std::sscanf(name.c_str(), "update_%" SCNd64 ".pt", &u) != 1) {
        continue;
      }
      found.emplace_back(2 * u + (name == "resume.pt" ? 1 : 0), entry.path());
    }
  }
  std::sort(found.begin(), found.end(), [](const auto& a, const auto& b) { return a.first > b.first; });
  std::vector<fs::path> out;
  for (const auto& [key, path] : found) out.push_back(path);
  if (out.empty())
    throw Error("run " + run_dir.string() + " holds no readable checkpoint to resume from (checkpoints/*.pt)" +
                (skipped->empty() ? "" : ": " + skipped->front()));
  return out;
}

std::string extension_refusal(const nlohmann::json& saved, const RunConfig& c, bool finished) {
  const int64_t had = saved.at("train").at("updates").get<int64_t>();
  if (c.updates <= had)
    return "train.updates=" + std::to_string(c.updates) + " does not extend it (it has " + std::to_string(had) + ")";
  auto annealed = [](const char* key, double from, double to) {
    return fmt::format(
        "{} anneals from {:g} to {:g} over train.updates, so its schedule depends on the run's length "
        "(a run meant to be extended keeps it constant: {}_final equal to it)",
        key, from, to, key);
  };
  if (c.lr != c.lr_final) return annealed("train.lr", c.lr, c.lr_final);
  if (c.entropy_coef != c.entropy_coef_final)
    return annealed("loss.entropy_coef", c.entropy_coef, c.entropy_coef_final);
  if (!c.predictive()) return "";
  const VAEOptions v = VAEOptions::from(c);
  if (v.lr != v.lr_final) return annealed("vae.lr", v.lr, v.lr_final);
  if (v.kl_anneal > 0)
    return "vae.kl_anneal raises beta_KL over a fraction of train.updates, so its schedule depends on the run's length";
  if (finished && v.buffer_episodes > 0)
    return "its VAE replay buffer (vae.buffer_episodes) is not kept once a run finishes";
  return "";
}

namespace {

// An extension: checks that only train.updates changed and that the run allows it, then turns
// final.pt into the periodic checkpoint of its update and records the new length.
void prepare_extension(const RunConfig& config, const fs::path& run_dir) {
  const fs::path config_path = run_dir / "config.json";
  const nlohmann::json saved = load_saved_config(config_path.string());
  nlohmann::json a = saved, b = config.resolved;
  a["train"].erase("updates"), b["train"].erase("updates");
  if (a != b) throw Error("cannot extend " + run_dir.string() + ": only train.updates may change");
  const fs::path final_pt = run_dir / "checkpoints" / "final.pt";
  const std::string why = extension_refusal(saved, config, fs::exists(final_pt));
  if (!why.empty()) throw Error("cannot extend " + run_dir.string() + ": " + why);
  if (fs::exists(final_pt)) {
    const fs::path periodic =
        run_dir / "checkpoints" / ("update_" + std::to_string(checkpoint_update(final_pt)) + ".pt");
    if (fs::exists(periodic))
      fs::remove(final_pt);
    else
      fs::rename(final_pt, periodic);
  }
  write_file_atomic(config_path, config.resolved.dump(2) + "\n");
}

// What differs between a run's config and the one its checkpoint was trained with, as
// "key: then -> now"; empty when the checkpoint records no digest (written before it existed:
// resumed as before) or the same settings.
std::vector<std::string> config_changes(const RunConfig& config, const std::string& run_config,
                                        const std::string& digest, const std::string& checkpoint) {
  if (digest.empty() || digest_matches(digest, canonical_config(config.resolved, config.source))) return {};
  const json then = canonical_config(json::parse(run_config), "checkpoint " + checkpoint);
  return differing_keys(then, canonical_config(config.resolved, config.source));
}

Error config_change_refusal(const fs::path& run_dir, const fs::path& checkpoint, const std::vector<std::string>& keys) {
  std::string list;
  for (const auto& k : keys) list += "\n  " + k;
  return Error("cannot resume " + run_dir.string() + ": its config.json differs from the config checkpoint " +
               checkpoint.string() + " was trained with:" + list +
               "\nrestore those values, or resume with --allow-config-change to continue with the edited config");
}

// An edited config.json would continue the run with other settings than its checkpoint's
// without a word (an edited seed not even used): refused before the run directory changes
// (an extension renames final.pt), against the newest checkpoint resume would take.
void refuse_config_change(const RunConfig& config, const fs::path& run_dir, const TrainOptions& options) {
  if (options.allow_config_change) return;
  const fs::path final_pt = run_dir / "checkpoints" / "final.pt";
  std::vector<std::string> skipped;
  const std::vector<fs::path> newest =
      fs::exists(final_pt) ? std::vector<fs::path>{final_pt} : resume_candidates(run_dir, &skipped);
  for (const fs::path& checkpoint : newest) {
    std::pair<std::string, std::string> recorded;
    try {
      recorded = checkpoint_config(checkpoint);
    } catch (const Error&) {
      continue;  // unreadable: resume skips it and says so
    }
    const auto changes = config_changes(config, recorded.first, recorded.second, checkpoint.string());
    if (!changes.empty()) throw config_change_refusal(run_dir, checkpoint, changes);
    return;
  }
}

// Checks the directory and the config before anything is written; a fresh run gets its
// config.json. Returns the checkpoints a resumed run may continue from.
std::vector<fs::path> prepare_run_dir(const RunConfig& config, const fs::path& run_dir, const TrainOptions& options,
                                      std::vector<std::string>* skipped) {
  if (options.resume) {
    const fs::path config_path = run_dir / "config.json";
    if (!fs::exists(config_path))
      throw Error("cannot resume " + run_dir.string() + ": it holds no run (no config.json)");
    refuse_config_change(config, run_dir, options);
    if (options.extend) prepare_extension(config, run_dir);
    if (load_saved_config(config_path.string()) != config.resolved)
      throw Error("cannot resume " + run_dir.string() + ": its config.json differs from the config given");
    return resume_candidates(run_dir, skipped);
  }
  if (fs::exists(run_dir / "config.json"))
    throw Error("run directory " + run_dir.string() +
                " already holds a run (config.json exists); choose another --out, or --resume it");
  require_empty_dir(run_dir, "run directory");
  fs::create_directories(run_dir / "checkpoints");
  write_file_atomic(run_dir / "config.json", config.resolved.dump(2) + "\n");
  return {};
}

// One training run: the rollout loop over the agent kind and the algorithm, its metrics,
// checkpoints and resume.
class Trainer {
 public:
  Trainer(const RunConfig& config, const fs::path& run_dir, const TrainOptions& options, const Task& task)
      : config_(config),
        config_digest_(config_digest(canonical_config(config.resolved, config.source))),
        run_dir_(run_dir),
        options_(options),
        spec_(task.spec()),
        terminal_(::isatty(STDERR_FILENO) == 1),
        log_(make_train_logger(run_dir / "train.log", terminal_)),
        kind_(make_agent_kind(config, spec_)),
        algorithm_(make_algorithm(config, spec_)),
        vec_(task, config.num_envs, config.seed, "train"),
        policy_(kind_->net(), config.agent_kind, config.seed, "train_actions"),
        rollout_(vec_, static_cast<int>(kind_->net()->initial_state(1).size(2)), config.gru()) {
    policy_.set_uniform(config.uniform_behaviour);
    if (config.normalize_rewards) normalizer_.emplace(spec_.discount);
    // Columns in metrics.csv order; the means are also what checkpoints save, in this order.
    for (const char* c : {"update", "env_steps", "wall_s"}) metrics_.declare_value(c);
    for (const char* c : {"charts/episode_return", "charts/discounted_return", "charts/episode_length"})
      metrics_.declare_mean(c);
    metrics_.declare_value("charts/sps");
    algorithm_->declare_metrics(metrics_);
    metrics_.declare_value("charts/learning_rate");  // set by the agent kind's schedule
    kind_->declare_metrics(metrics_);
    if (normalizer_) metrics_.declare_value("charts/reward_norm_scale");
  }

  TrainSummary run(const std::vector<fs::path>& candidates, std::vector<std::string> skipped);

 private:
  void log_setup();
  void record_provenance() const;
  void resume(const std::vector<fs::path>& candidates, std::vector<std::string> skipped);
  void restore(const fs::path& from);
  void load_initial_weights();
  void checkpoint(const std::string& name);
  void write_row(int64_t update);
  bool stop_requested(int64_t update);  // writes resume.pt and fills the summary when it stops
  void finish();
  double wall_now() const {
    return wall_before_ + std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  }

  const RunConfig& config_;
  const std::string config_digest_;  // of the canonical config, recorded in each checkpoint
  const fs::path run_dir_;
  const TrainOptions& options_;
  const TaskSpec& spec_;
  const bool terminal_;
  std::shared_ptr<spdlog::logger> log_;
  std::unique_ptr<AgentKind> kind_;
  std::unique_ptr<Algorithm> algorithm_;
  VecEnv vec_;
  AgentPolicy policy_;
  Rollout rollout_;
  std::optional<RewardNormalizer> normalizer_;  // loss.normalize_rewards
  IntervalMetrics metrics_;
  std::unique_ptr<MetricsWriter> writer_;
  TrainingState state_;
  TrainSummary summary_;
  // Wall time of the run so far, across resumes (the timing columns are the only ones a
  // resume changes).
  double wall_before_ = 0, last_row_wall_ = 0;
  int64_t last_row_steps_ = 0;
  std::chrono::steady_clock::time_point start_ = std::chrono::steady_clock::now();
  std::string last_checkpoint_ = "(none)";
};

void Trainer::log_setup() {
  for (const std::string& line : config_.deprecations) log_->warn(line);
  log_->info(
      "task {} | agent {} | hidden {} ({}) bottleneck {} | init {} | input embeddings {} | {} envs x {} "
      "updates | seed {}",
      spec_.id, config_.agent_kind, config_.hidden_size, config_.cell, config_.bottleneck, config_.init,
      config_.embed_dim > 0 ? std::to_string(config_.embed_dim) : std::string("none"), config_.num_envs,
      config_.updates, config_.seed);
  // What the coefficients are in raw-reward units (config.json keeps what was configured).
  const json effective = effective_coefficients(config_);
  write_file_atomic(run_dir_ / "effective_coefficients.json", effective.dump(2) + "\n");
  log_->info(
      "effective A2C coefficients on raw rewards (reward_scale {}): entropy {} -> {}, value {}, max_grad_norm "
      "{} (effective_coefficients.json)",
      config_.reward_scale, effective["entropy_coef"]["effective"].get<double>(),
      effective["entropy_coef_final"]["effective"].get<double>(), effective["value_coef"]["effective"].get<double>(),
      effective["max_grad_norm"]["effective"].get<double>());
  if (const std::string d = algorithm_->describe(); !d.empty()) log_->info(d);
  if (config_.uniform_behaviour)
    log_->info(
        "behaviour: a fixed uniform random policy acts and the policy stays untrained (train.behaviour); "
        "only the VAE learns");
  if (const std::string line = kind_->describe(); !line.empty()) log_->info(line);
}

void Trainer::checkpoint(const std::string& name) {
  // A step can overflow the weights with a finite loss; the next loss would be NaN, but the
  // checkpoint written in between must not hold them.
  if (!kind_->weights_finite())
    throw Error("training diverged by update " + std::to_string(state_.update) + ": the weights are not finite, so " +
                name + " was not written; the last checkpoint, " + last_checkpoint_ + ", holds finite weights");
  state_.env_rngs = vec_.rng_states();
  state_.policy_rng = policy_.rng().state();
  state_.interval_stats = metrics_.saved_means();
  state_.wall_seconds = wall_now();
  state_.last_row_wall_seconds = last_row_wall_;
  state_.last_row_env_steps = last_row_steps_;
  state_.last_logged_return = summary_.final_return;
  // Only a resume point needs the replay buffer; the other checkpoints are models to evaluate.
  state_.buffer.reset();
  kind_->save_state(state_, name == "resume.pt");
  if (normalizer_) state_.return_stats = normalizer_->stats();
  state_.run_config = config_.resolved.dump();
  state_.config_digest = config_digest_;
  save_checkpoint(run_dir_ / "checkpoints" / name, *kind_->net(), kind_->optimizers(), state_);
  last_checkpoint_ = (run_dir_ / "checkpoints" / name).string();
}

// Loads one resume point into the model, optimizers and streams; throws if it cannot be
// continued from bit for bit.
void Trainer::restore(const fs::path& from) {
  state_ = load_checkpoint(from, *kind_->net(), kind_->optimizers());
  // Loading replaced the parameters' storage: make them views of the flat buffers again.
  kind_->weights_loaded();
  if (static_cast<int>(state_.env_rngs.size()) != config_.num_envs)
    throw Error("checkpoint " + from.string() + ": holds " + std::to_string(state_.env_rngs.size()) +
                " env streams, the run has " + std::to_string(config_.num_envs));
  vec_.set_rng_states(state_.env_rngs);
  policy_.rng().set_state(state_.policy_rng);
  if (!metrics_.restore_means(state_.interval_stats) &&
      (!state_.interval_stats.empty() || state_.update % config_.log_interval != 0))
    throw Error("checkpoint " + from.string() +
                ": holds no logging-interval state (written by an older metarl?); cannot resume mid-interval");
  kind_->restore_state(state_, from.string(), true);
  if (normalizer_) {
    if (!state_.return_stats && state_.update > 0)
      throw Error("checkpoint " + from.string() + ": holds no return statistics (loss.normalize_rewards)");
    if (state_.return_stats) normalizer_->restore(*state_.return_stats);
  }
}

void Trainer::resume(const std::vector<fs::path>& candidates, std::vector<std::string> skipped) {
  fs::path resumed_from;
  for (const fs::path& candidate : candidates) {
    try {
      restore(candidate);
      resumed_from = candidate;
      break;
    } catch (const Error& e) {
      skipped.push_back(e.what());
    }
  }
  for (const std::string& why : skipped) log_->warn("skipped a checkpoint: {}", why);
  if (resumed_from.empty())
    throw Error("cannot resume " + run_dir_.string() + ": no checkpoint can be continued from (" +
                std::to_string(skipped.size()) + " tried; the newest: " + skipped.front() + ")");
  // Refused before anything was written (prepare_run_dir) unless allowed; here it is logged.
  const std::vector<std::string> changes =
      config_changes(config_, state_.run_config, state_.config_digest, resumed_from.string());
  if (!changes.empty()) {
    if (!options_.allow_config_change) throw config_change_refusal(run_dir_, resumed_from, changes);
    std::string list;
    for (const auto& k : changes) list += "\n  " + k;
    log_->warn("resuming with a config changed since checkpoint {} (--allow-config-change):{}", resumed_from.string(),
               list);
  }
  wall_before_ = state_.wall_seconds;
  last_row_wall_ = state_.last_row_wall_seconds;
  last_row_steps_ = state_.last_row_env_steps;
  summary_.final_return = state_.last_logged_return;
  summary_.resumed_from = state_.update;
  last_checkpoint_ = resumed_from.string();
  log_->info("resumed from {} at update {} ({} env steps)", resumed_from.string(), state_.update, state_.env_steps);
}

// Transfer: the weights of another run; the optimizers, counters and streams start afresh.
void Trainer::load_initial_weights() {
  const fs::path from = config_.init_checkpoint;
  if (!fs::exists(from))
    throw Error(config_.source + ": key 'train.init_checkpoint': " + from.string() + " does not exist");
  const TrainingState other = load_checkpoint(from, *kind_->net(), {});
  kind_->weights_loaded();
  log_->info("initial weights from {} (update {} of its run)", from.string(), other.update);
  // Transfer loads another task's weights by design; the log says which task they learned.
  const json written = json::parse(other.run_config.empty() ? "{}" : other.run_config, nullptr, false);
  if (written.is_object() && written.contains("task") && written["task"] != config_.resolved.value("task", json()))
    log_->info("the initial weights were trained on task {}; this run trains on {}", written["task"].dump(),
               config_.resolved.value("task", json()).dump());
}

void Trainer::write_row(int64_t update) {
  const double wall = wall_now();
  const double seconds = wall - last_row_wall_;
  metrics_.set("update", static_cast<double>(update));
  metrics_.set("env_steps", static_cast<double>(state_.env_steps));
  metrics_.set("wall_s", wall);
  const double sps = seconds > 0 ? static_cast<double>(state_.env_steps - last_row_steps_) / seconds : 0.0;
  metrics_.set("charts/sps", sps);
  writer_->add_row(metrics_.row());
  const double ret = metrics_.mean("charts/episode_return");
  const double eta = wall / static_cast<double>(update) * static_cast<double>(config_.updates - update);
  const std::string line =
      fmt::format("update {}/{} | env steps {} | SPS {:.0f} | return {:.2f} | entropy {:.3f} | ETA {}", update,
                  config_.updates, state_.env_steps, sps, ret, metrics_.mean("losses/entropy"), format_duration(eta));
  log_->info(line);
  if (terminal_) std::fprintf(stderr, "\r\033[K%s", line.c_str());
  summary_.final_return = ret;
  last_row_wall_ = wall;
  last_row_steps_ = state_.env_steps;
  metrics_.reset_means();
}

bool Trainer::stop_requested(int64_t update) {
  const bool stop = (options_.stop != nullptr && options_.stop->load()) ||
                    (options_.stop_after_update > 0 && update == options_.stop_after_update);
  if (!stop || update == config_.updates) return false;
  checkpoint("resume.pt");
  if (terminal_) std::fprintf(stderr, "\n");
  log_->info("interrupted after update {} ({} env steps); checkpoint {}; continue with: metarl train --resume {}",
             update, state_.env_steps, (run_dir_ / "checkpoints" / "resume.pt").string(), run_dir_.string());
  summary_.interrupted = true;
  summary_.env_steps = state_.env_steps;
  summary_.wall_seconds = wall_now();
  return true;
}

// One entry per start or resume in RUN/provenance.json: which build trained from which update.
void Trainer::record_provenance() const {
  const fs::path file = run_dir_ / "provenance.json";
  json entries = json::array();
  if (fs::exists(file)) {
    try {
      entries = load_json_file(file.string());
    } catch (const Error& e) {
      log_->warn("{}: unreadable ({}); starting it afresh", file.string(), e.what());
    }
    if (!entries.is_array()) entries = json::array();
  }
  const std::time_t now = std::time(nullptr);
  char when[32];
  std::strftime(when, sizeof when, "%Y-%m-%dT%H:%M:%SZ", std::gmtime(&now));
  const std::string build = options_.build.empty() ? "unknown" : options_.build;
  entries.push_back({{"build", build}, {"from_update", state_.update}, {"started", when}});
  write_file_atomic(file, entries.dump(2) + "\n");
  log_->info("trained by {} from update {}", build, state_.update);
}

TrainSummary Trainer::run(const std::vector<fs::path>& candidates, std::vector<std::string> skipped) {
  if (const int stale = remove_stale_temporaries(run_dir_))
    log_->info("removed {} temporary file(s) a killed writer left in {}", stale, run_dir_.string());
  log_setup();
  if (options_.resume) {
    resume(candidates, std::move(skipped));
  } else {
    if (!config_.init_checkpoint.empty()) load_initial_weights();
    checkpoint("untrained.pt");
  }
  record_provenance();
  int64_t dropped = 0;
  writer_ = std::make_unique<MetricsWriter>(options_.resume
                                                ? MetricsWriter::resume(run_dir_ / "metrics.csv", metrics_.names(),
                                                                        state_.update, config_.log_interval, &dropped)
                                                : MetricsWriter(run_dir_ / "metrics.csv", metrics_.names()));
  if (dropped > 0)
    log_->info("metrics.csv: dropped {} row(s) written after update {} (the checkpoint's): they are trained again",
               dropped, state_.update);
  const EpisodeStats episode_stats = {&metrics_.stats("charts/episode_return"),
                                      &metrics_.stats("charts/discounted_return"),
                                      &metrics_.stats("charts/episode_length")};
  start_ = std::chrono::steady_clock::now();
  for (int64_t update = state_.update + 1; update <= config_.updates; ++update) {
    state_.env_steps += collect_rollout(vec_, policy_, config_.reward_scale, rollout_, episode_stats);
    if (normalizer_) {
      normalizer_->apply(rollout_);
      metrics_.set("charts/reward_norm_scale", normalizer_->last_scale());
    }
    UpdateContext ctx;
    ctx.update = update;
    // Linear schedules from the first to the last update.
    ctx.progress = config_.updates > 1 ? static_cast<double>(update - 1) / (config_.updates - 1) : 1.0;
    ctx.check = [this, update](double value, const char* what) {
      require_finite(value, what, update, last_checkpoint_);
    };
    kind_->set_progress(ctx.progress, metrics_);
    algorithm_->update(rollout_, *kind_, ctx, metrics_);
    state_.update = update;
    if (update % config_.log_interval == 0 || update == config_.updates) write_row(update);
    if (config_.checkpoint_interval > 0 && update % config_.checkpoint_interval == 0 && update != config_.updates) {
      checkpoint("update_" + std::to_string(update) + ".pt");
      if (config_.predictive() && VAEOptions::from(config_).buffer_episodes > 0)
        checkpoint("resume.pt");  // a killed replay run's
    }
    if (options_.kill_after_update > 0 && update == options_.kill_after_update) {
      summary_.interrupted = true;
      summary_.updates = state_.update;
      return summary_;
    }
    if (stop_requested(update)) {
      summary_.updates = state_.update;
      return summary_;
    }
  }
  finish();
  return summary_;
}

void Trainer::finish() {
  if (terminal_) std::fprintf(stderr, "\n");
  checkpoint("final.pt");
  // A resume point older than the final checkpoint would only mislead.
  fs::remove(run_dir_ / "checkpoints" / "resume.pt");
  summary_.updates = state_.update;
  summary_.env_steps = state_.env_steps;
  summary_.wall_seconds = wall_now();
  log_->info("done: {} updates, {} env steps in {:.1f} s; final checkpoint {}", summary_.updates, summary_.env_steps,
             summary_.wall_seconds, (run_dir_ / "checkpoints" / "final.pt").string());
}

}  // namespace

TrainSummary train(const RunConfig& config, const fs::path& run_dir, const TrainOptions& options) {
  const RunLock lock(run_dir, options.resume ? "train --resume" : "train");
  // Before anything is written: a run refused for its size leaves its directory empty.
  const auto task = make_task(config.task);
  check_resources(training_memory(config, task->spec()), "training " + task->spec().id +
                                                             " (train.num_envs, agent.hidden_size, "
                                                             "vae.buffer_episodes)");
  std::vector<std::string> skipped;  // unreadable checkpoints passed over, for the log
  const std::vector<fs::path> candidates = prepare_run_dir(config, run_dir, options, &skipped);
  TrainSummary summary;
  {
    Trainer trainer(config, run_dir, options, *task);
    summary = trainer.run(candidates, std::move(skipped));
  }
  spdlog::drop("train");
  return summary;
}

}  // namespace metarl
