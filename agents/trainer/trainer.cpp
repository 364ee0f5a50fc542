#include "trainer/trainer.h"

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

#include "a2c/a2c.h"
#include "metarl/core/error.h"
#include "metarl/core/files.h"
#include "metarl/core/resources.h"
#include "metarl/core/run_lock.h"
#include "metarl/core/stats.h"
#include "metarl/registry.h"
#include "policy/agent_policy.h"
#include "predictive/episode_buffer.h"
#include "predictive/vae_loss.h"
#include "recurrence/packed_steps.h"
#include "rl2/rl2.h"
#include "trainer/checkpoint.h"
#include "trainer/flat_parameters.h"
#include "trainer/metrics.h"
#include "trainer/rollout.h"

namespace metarl {
namespace fs = std::filesystem;

RecurrentAgent make_agent(const RunConfig& config, const TaskSpec& spec) {
  // Initial weights come from the run seed's "init" stream, nothing else.
  torch::manual_seed(stream_seed(config.seed, "init", 0));
  const bool continuous = !spec.action.discrete;
  const int num_actions = spec.action.discrete ? spec.action.n : spec.action.dim();
  if (!config.predictive()) {
    RL2Options o;
    o.input_dim = spec.input_dim();
    o.obs_dim = spec.obs_dim;
    o.action_width = spec.action.input_width();
    o.continuous = continuous;
    o.num_actions = num_actions;
    o.hidden_size = config.hidden_size;
    o.bottleneck = config.bottleneck;
    o.mlp_hidden = config.mlp_hidden;
    o.gru = config.gru;
    o.embed_dim = config.embed_dim;
    o.init = init_scheme_from_name(config.init);
    return RL2Net(o).ptr();
  }
  PredictiveOptions o;
  o.input_dim = spec.input_dim();
  o.continuous = continuous;
  o.num_actions = num_actions;
  o.action_width = spec.action.input_width();
  o.hidden_size = config.hidden_size;
  o.latent = config.bottleneck / 2;
  o.mlp_hidden = config.mlp_hidden;
  o.decoder_hidden = config.decoder_hidden;
  o.gru = config.gru;
  o.policy_gradient_to_encoder = config.policy_gradient_to_encoder();
  o.reward_likelihood = spec.reward_likelihood;
  o.reward_classes = static_cast<int>(spec.reward_values.size());
  o.obs_likelihood = spec.obs_likelihood;
  o.obs_dim = spec.obs_dim;
  o.embed_dim = config.embed_dim;
  o.init = init_scheme_from_name(config.init);
  o.policy_obs = config.policy_obs;
  return PredictiveNet(o).ptr();
}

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

// Rare (no built-in task truncates), so these few episodes are simply replayed through the
// network's forward.
torch::Tensor truncation_values(RecurrentAgentImpl& net, const torch::Tensor& inputs, const std::vector<int>& lengths,
                                const std::vector<uint8_t>& truncated) {
  std::vector<int64_t> envs;
  for (size_t i = 0; i < truncated.size(); ++i)
    if (truncated[i]) envs.push_back(static_cast<int64_t>(i));
  if (envs.empty()) return {};
  torch::NoGradGuard no_grad;
  const auto m = static_cast<int64_t>(envs.size());
  const torch::Tensor values =
      net.forward(inputs.index_select(1, torch::tensor(envs)), net.initial_state(m)).values.contiguous();
  torch::Tensor out = torch::zeros({inputs.size(0), static_cast<int64_t>(lengths.size())});
  for (int64_t j = 0; j < m; ++j) {
    const int len = lengths[envs[j]];
    out[len][envs[j]] = values[len][j];
  }
  return out;
}

// Divergence stops the run before the bad step reaches the weights, so every checkpoint
// already written stays a finite model.
void require_finite(double value, const char* what, int64_t update, const std::string& last_checkpoint) {
  if (std::isfinite(value)) return;
  throw Error("training diverged at update " + std::to_string(update) + ": " + what + " is " +
              (std::isnan(value) ? "NaN" : "infinite") + "; stopped before the step, so the last checkpoint, " +
              last_checkpoint +
              ", holds finite weights (lower train.lr or a2c.reward_scale, or set a2c.max_grad_norm > 0)");
}

ResourceEstimate training_memory(const RunConfig& c, const TaskSpec& spec) {
  const double T = spec.horizon, D = spec.input_dim(), H = c.hidden_size, A = spec.action.input_width();
  // Floats per env step of an update: the rollout (inputs, states, rewards, actions,
  // returns) and its packed copies, then the forward's activations and their gradients
  // (embeddings, recurrence, bottleneck, policy MLP, heads), and the VAE's where it trains on
  // the rollout. A factor 2 for the allocator's slack and temporaries.
  double per_step = 2 * (D + H) + 4 + 3 * (3 * c.embed_dim + 4 * H + c.bottleneck + 2 * c.mlp_hidden + A + 2);
  const double vae_per_step = c.predictive() ? 3 * (2 * c.decoder_hidden + 4 * c.bottleneck + D + 2) : 0;
  double steps = T * c.num_envs, bytes = 2 * 4 * steps * (per_step + (c.buffer_episodes > 0 ? 0 : vae_per_step));
  if (c.buffer_episodes > 0) {
    bytes += 4.0 * c.buffer_episodes * (T + 1) * D + 8.0 * c.buffer_episodes;  // the replay buffer
    bytes += 2 * 4 * T * c.batch_episodes * (3 * (3 * c.embed_dim + 4 * H + c.bottleneck) + vae_per_step);
  }
  char detail[160];
  std::snprintf(detail, sizeof detail, "%d envs x %d steps an update, %.0f floats a step%s", c.num_envs, spec.horizon,
                per_step, c.buffer_episodes > 0 ? ", and the replay buffer" : "");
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

TrainSummary train(const RunConfig& config, const fs::path& run_dir, const TrainOptions& options) {
  const RunLock lock(run_dir, options.resume ? "train --resume" : "train");
  // Before anything is written: a run refused for its size leaves its directory empty.
  const auto task = make_task(config.task);
  const TaskSpec& spec = task->spec();
  check_resources(training_memory(config, spec), "training " + spec.id +
                                                     " (train.num_envs, agent.hidden_size, "
                                                     "vae.buffer_episodes)");
  std::vector<fs::path> candidates;
  std::vector<std::string> skipped;  // unreadable checkpoints passed over, for the log
  if (options.resume) {
    const fs::path config_path = run_dir / "config.json";
    if (!fs::exists(config_path))
      throw Error("cannot resume " + run_dir.string() + ": it holds no run (no config.json)");
    if (load_saved_config(config_path.string()) != config.resolved)
      throw Error("cannot resume " + run_dir.string() + ": its config.json differs from the config given");
    candidates = resume_candidates(run_dir, &skipped);
  } else {
    if (fs::exists(run_dir / "config.json"))
      throw Error("run directory " + run_dir.string() +
                  " already holds a run (config.json exists); choose another --out, or --resume it");
    require_empty_dir(run_dir, "run directory");
    fs::create_directories(run_dir / "checkpoints");
    write_file_atomic(run_dir / "config.json", config.resolved.dump(2) + "\n");
  }

  const bool terminal = ::isatty(STDERR_FILENO) == 1;
  auto log = make_train_logger(run_dir / "train.log", terminal);
  if (const int stale = remove_stale_temporaries(run_dir))
    log->info("removed {} temporary file(s) a killed writer left in {}", stale, run_dir.string());

  RecurrentAgent net = make_agent(config, spec);
  // The parameter groups are fixed for the run: build them once, not every update.
  // Packed into one buffer each: the optimizer step and clipping are then a few ops in all.
  FlatParameters policy_flat(net->policy_parameters());
  const std::vector<torch::Tensor> policy_params = policy_flat.as_list();
  torch::optim::Adam optimizer(policy_params, torch::optim::AdamOptions(config.lr).eps(config.adam_eps));
  // Predictive kinds: the VAE (encoder and decoders) has its own optimizer, noise and buffer.
  auto* vae = dynamic_cast<PredictiveNetImpl*>(net.get());
  std::unique_ptr<torch::optim::Adam> vae_optimizer;
  std::unique_ptr<EpisodeBuffer> buffer;
  Rng vae_rng(config.seed, "vae", 0);
  VAESettings vae_settings;
  std::vector<torch::Tensor> vae_params;
  std::unique_ptr<FlatParameters> vae_flat;
  if (vae) {
    vae_flat = std::make_unique<FlatParameters>(vae->vae_parameters());
    vae_params = vae_flat->as_list();
    vae_optimizer = std::make_unique<torch::optim::Adam>(
        vae_params, torch::optim::AdamOptions(config.vae_lr).eps(config.vae_adam_eps));
    vae_settings = make_vae_settings(spec, config.kl_coef, config.gaussian_std);
    if (config.buffer_episodes > 0)
      buffer = std::make_unique<EpisodeBuffer>(config.buffer_episodes, spec.horizon, spec.input_dim());
  }

  const int N = config.num_envs;
  const int T = spec.horizon;
  VecEnv vec(*task, N, config.seed, "train");
  AgentPolicy policy(net, config.agent_kind, config.seed, "train_actions");

  log->info(
      "task {} | agent {} | hidden {} ({}) bottleneck {} | init {} | input embeddings {} | {} envs x {} "
      "updates | seed {}",
      spec.id, config.agent_kind, config.hidden_size, config.gru ? "gru" : "rnn", config.bottleneck, config.init,
      config.embed_dim > 0 ? std::to_string(config.embed_dim) : std::string("none"), N, config.updates, config.seed);
  // What the coefficients are in raw-reward units (config.json keeps what was configured).
  const json effective = effective_coefficients(config);
  write_file_atomic(run_dir / "effective_coefficients.json", effective.dump(2) + "\n");
  log->info(
      "effective A2C coefficients on raw rewards (reward_scale {}): entropy {} -> {}, value {}, max_grad_norm "
      "{} (effective_coefficients.json)",
      config.reward_scale, effective["entropy_coef"]["effective"].get<double>(),
      effective["entropy_coef_final"]["effective"].get<double>(), effective["value_coef"]["effective"].get<double>(),
      effective["max_grad_norm"]["effective"].get<double>());
  if (vae)
    log->info(
        "vae: latent {} | reward {} | observation {} | beta_KL {} | lr {} | {} | {} step(s) per update | policy "
        "reads {}",
        config.bottleneck / 2, likelihood_name(spec.reward_likelihood), likelihood_name(spec.obs_likelihood),
        config.kl_coef, config.vae_lr,
        buffer ? fmt::format("replay {} episodes, batches of {}", config.buffer_episodes, config.batch_episodes)
               : std::string("fresh rollout"),
        config.vae_steps_per_update, config.policy_obs ? "b_t and o_t" : "b_t");

  RunningStats ep_return, ep_discounted, ep_length, l_policy, l_value, l_entropy, l_total, l_grad;
  RunningStats l_elbo, l_reward_nll, l_obs_nll, l_kl, l_vae_grad;
  // The open logging interval, as checkpoints save and restore it.
  const std::vector<RunningStats*> interval = {&ep_return, &ep_discounted, &ep_length, &l_policy, &l_value,
                                               &l_entropy, &l_total,       &l_grad,    &l_elbo,   &l_reward_nll,
                                               &l_obs_nll, &l_kl,          &l_vae_grad};
  TrainSummary summary;
  TrainingState state;
  // Wall time of the run so far, across resumes (the timing columns are the only ones a
  // resume changes).
  double wall_before = 0, last_row_wall = 0;
  int64_t last_row_steps = 0;
  auto start = std::chrono::steady_clock::now();
  auto wall_now = [&] {
    return wall_before + std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  };

  const std::string config_text = config.resolved.dump();
  std::string last_checkpoint = "(none)";
  auto checkpoint = [&](const std::string& name) {
    // A step can overflow the weights with a finite loss; the next loss would be NaN, but the
    // checkpoint written in between must not hold them.
    const bool finite = torch::isfinite(policy_flat.tensor()).all().item<bool>() &&
                        (!vae_flat || torch::isfinite(vae_flat->tensor()).all().item<bool>());
    if (!finite)
      throw Error("training diverged by update " + std::to_string(state.update) + ": the weights are not finite, so " +
                  name + " was not written; the last checkpoint, " + last_checkpoint + ", holds finite weights");
    state.env_rngs = vec.rng_states();
    state.policy_rng = policy.rng().state();
    state.vae_rng = vae_rng.state();
    state.interval_stats.clear();
    for (const RunningStats* r : interval) state.interval_stats.push_back(*r);
    state.wall_seconds = wall_now();
    state.last_row_wall_seconds = last_row_wall;
    state.last_row_env_steps = last_row_steps;
    state.last_logged_return = summary.final_return;
    // Only a resume point needs the replay buffer; the other checkpoints are models to evaluate.
    state.buffer.reset();
    if (buffer && name == "resume.pt") state.buffer = buffer->state();
    state.run_config = config_text;
    save_checkpoint(run_dir / "checkpoints" / name, *net, {&optimizer, vae_optimizer.get()}, state);
    last_checkpoint = (run_dir / "checkpoints" / name).string();
  };
  // Loads one resume point into the model, optimizers and streams; throws if it cannot be
  // continued from bit for bit.
  auto restore = [&](const fs::path& from) {
    state = load_checkpoint(from, *net, {&optimizer, vae_optimizer.get()});
    // Loading replaced the parameters' storage: make them views of the flat buffers again.
    policy_flat.repack();
    if (vae_flat) vae_flat->repack();
    if (static_cast<int>(state.env_rngs.size()) != N)
      throw Error("checkpoint " + from.string() + ": holds " + std::to_string(state.env_rngs.size()) +
                  " env streams, the run has " + std::to_string(N));
    vec.set_rng_states(state.env_rngs);
    policy.rng().set_state(state.policy_rng);
    vae_rng.set_state(state.vae_rng);
    if (state.interval_stats.size() == interval.size()) {
      for (size_t i = 0; i < interval.size(); ++i) *interval[i] = state.interval_stats[i];
    } else if (!state.interval_stats.empty() || (state.update % config.log_interval != 0)) {
      throw Error("checkpoint " + from.string() +
                  ": holds no logging-interval state (written by an older metarl?); cannot resume mid-interval");
    }
    if (buffer && state.buffer)
      buffer->restore(*state.buffer);
    else if (buffer && state.update > 0)
      throw Error("checkpoint " + from.string() +
                  ": holds no replay buffer, which only checkpoints/resume.pt keeps; a replay run cannot resume "
                  "bit for bit without it");
  };
  if (options.resume) {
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
    for (const std::string& why : skipped) log->warn("skipped a checkpoint: {}", why);
    if (resumed_from.empty())
      throw Error("cannot resume " + run_dir.string() + ": no checkpoint can be continued from (" +
                  std::to_string(skipped.size()) + " tried; the newest: " + skipped.front() + ")");
    wall_before = state.wall_seconds;
    last_row_wall = state.last_row_wall_seconds;
    last_row_steps = state.last_row_env_steps;
    summary.final_return = state.last_logged_return;
    summary.resumed_from = state.update;
    last_checkpoint = resumed_from.string();
    log->info("resumed from {} at update {} ({} env steps)", resumed_from.string(), state.update, state.env_steps);
  } else {
    if (!config.init_checkpoint.empty()) {
      // Transfer: the weights of another run; the optimizers, counters and streams start afresh.
      const fs::path from = config.init_checkpoint;
      if (!fs::exists(from))
        throw Error(config.source + ": key 'train.init_checkpoint': " + from.string() + " does not exist");
      const TrainingState other = load_checkpoint(from, *net, {});
      policy_flat.repack();
      if (vae_flat) vae_flat->repack();
      log->info("initial weights from {} (update {} of its run)", from.string(), other.update);
      // Transfer loads another task's weights by design; the log says which task they learned.
      const json written = json::parse(other.run_config.empty() ? "{}" : other.run_config, nullptr, false);
      if (written.is_object() && written.contains("task") && written["task"] != config.resolved.value("task", json()))
        log->info("the initial weights were trained on task {}; this run trains on {}", written["task"].dump(),
                  config.resolved.value("task", json()).dump());
    }
    checkpoint("untrained.pt");
  }

  std::vector<std::string> columns = {"update",
                                      "env_steps",
                                      "wall_s",
                                      "charts/episode_return",
                                      "charts/discounted_return",
                                      "charts/episode_length",
                                      "charts/sps",
                                      "losses/policy",
                                      "losses/value",
                                      "losses/entropy",
                                      "losses/total",
                                      "losses/grad_norm",
                                      "charts/learning_rate"};
  if (vae)
    for (const char* c : {"losses/elbo", "losses/reward_nll", "losses/obs_nll", "losses/kl", "losses/vae_grad_norm",
                          "charts/vae_learning_rate"})
      columns.emplace_back(c);
  MetricsWriter metrics = options.resume ? MetricsWriter::resume(run_dir / "metrics.csv", columns, state.update)
                                         : MetricsWriter(run_dir / "metrics.csv", columns);

  Rollout rollout(vec, config.hidden_size);
  const torch::Tensor &inputs = rollout.inputs, &actions = rollout.actions, &states = rollout.states;
  const std::vector<int>& lengths = rollout.lengths;
  const std::vector<uint8_t>& truncated = rollout.truncated;
  const bool continuous = rollout.continuous;
  torch::Tensor returns = torch::zeros({T, N});
  const double gamma = spec.discount;

  const double policy_clip = config.max_grad_norm > 0 ? config.max_grad_norm : std::numeric_limits<double>::infinity();
  const double vae_clip =
      config.vae_max_grad_norm > 0 ? config.vae_max_grad_norm : std::numeric_limits<double>::infinity();
  start = std::chrono::steady_clock::now();
  for (int64_t update = state.update + 1; update <= config.updates; ++update) {
    // ---- rollout: one episode per env, no autograd ----
    state.env_steps +=
        collect_rollout(vec, policy, config.reward_scale, rollout, {&ep_return, &ep_discounted, &ep_length});
    const int t = rollout.steps;
    float* rew_ptr = rollout.rewards.data_ptr<float>();

    // ---- update: the live steps, packed, from the states the acting step computed ----
    const torch::Tensor episode_inputs = inputs.narrow(0, 0, t + 1);
    const PackedSteps packed = pack_episodes(lengths);
    const torch::Tensor packed_inputs = packed.gather(episode_inputs);
    // With a replay buffer the VAE trains on replayed episodes, so the rollout's pass needs no
    // gradient into the predictive agent's encoder (joint_rl's policy gradient aside).
    AgentOutput out = net->forward_packed(packed_inputs, packed, packed.gather(states), !buffer);
    const torch::Tensor bootstrap =
        config.bootstrap_truncation ? truncation_values(*net, episode_inputs, lengths, truncated) : torch::Tensor();
    episode_returns(rew_ptr, bootstrap.defined() ? bootstrap.data_ptr<float>() : nullptr, lengths.data(),
                    truncated.data(), t, N, gamma, bootstrap.defined(), returns.data_ptr<float>());
    // Linear schedules from the first to the last update.
    const double progress = config.updates > 1 ? static_cast<double>(update - 1) / (config.updates - 1) : 1.0;
    const double lr = config.lr + progress * (config.lr_final - config.lr);
    const double vae_lr = config.vae_lr + progress * (config.vae_lr_final - config.vae_lr);
    const double entropy_coef = config.entropy_coef + progress * (config.entropy_coef_final - config.entropy_coef);
    for (auto& group : optimizer.param_groups()) static_cast<torch::optim::AdamOptions&>(group.options()).lr(lr);
    if (vae_optimizer)
      for (auto& group : vae_optimizer->param_groups())
        static_cast<torch::optim::AdamOptions&>(group.options()).lr(vae_lr);
    // The loss's gradient w.r.t. the outputs is written out (a2c_gradients); autograd takes it
    // from there through the network.
    // Packed rows as a [K, 1] batch: every row is a live step.
    const int64_t K = packed.rows();
    const A2CGradients loss =
        a2c_gradients(out.logits.view({K, 1, -1}), out.values.view({K, 1}), packed.gather(actions).unsqueeze(1),
                      packed.gather(returns).unsqueeze(1), torch::ones({K, 1}), K, config.value_coef, entropy_coef,
                      continuous ? net->log_std() : torch::Tensor());
    require_finite(loss.total, "the A2C loss", update, last_checkpoint);
    std::vector<torch::Tensor> roots = {out.logits, out.values},
                               root_grads = {loss.logits.view_as(out.logits), loss.values.view_as(out.values)};
    if (continuous) roots.push_back(net->log_std()), root_grads.push_back(loss.log_std);
    optimizer.zero_grad();
    if (vae) {
      if (buffer) buffer->add(episode_inputs, lengths);
      // The VAE's first step shares the backward pass with A2C; its gradients reach only the
      // encoder and decoders (and the encoder also gets the policy gradient under joint_rl).
      for (int step = 0; step < config.vae_steps_per_update; ++step) {
        VAELoss vl;
        const int L = config.bottleneck / 2;
        if (buffer) {
          const EpisodeBatch batch = buffer->sample(config.batch_episodes, vae_rng);
          const int64_t steps = batch.mask.size(0);
          const PackedSteps bp = pack_episodes(batch.mask);
          const torch::Tensor b = vae->encode_packed(bp.gather(batch.inputs), bp);
          // Drawn padded, as many as before the packing: the stream stays the same.
          const torch::Tensor eps = bp.gather(standard_normal(vae_rng, {steps, batch.mask.size(1), L}));
          vl = vae_loss(*vae, b, bp.gather(batch.inputs, 1), bp, eps, vae_settings);
        } else {
          const torch::Tensor b = step == 0 ? out.bottleneck : vae->encode_packed(packed_inputs, packed);
          const torch::Tensor eps = packed.gather(standard_normal(vae_rng, {t, N, L}));
          vl = vae_loss(*vae, b, packed.gather(episode_inputs, 1), packed, eps, vae_settings);
        }
        vae_optimizer->zero_grad();
        const double elbo = vl.total.item<double>();
        require_finite(elbo, "the VAE loss", update, last_checkpoint);
        if (step == 0) {
          roots.push_back(vl.total), root_grads.push_back(torch::ones_like(vl.total));
          torch::autograd::backward(roots, root_grads);
          const double norm = torch::nn::utils::clip_grad_norm_(policy_params, policy_clip);
          require_finite(norm, "the policy gradient's norm", update, last_checkpoint);
          l_grad.add(norm);
          optimizer.step();
        } else {
          vl.total.backward();
        }
        const double vae_norm = torch::nn::utils::clip_grad_norm_(vae_params, vae_clip);
        require_finite(vae_norm, "the VAE gradient's norm", update, last_checkpoint);
        l_vae_grad.add(vae_norm);
        vae_optimizer->step();
        l_elbo.add(elbo);
        l_reward_nll.add(vl.reward_nll.item<double>());
        l_obs_nll.add(vl.obs_nll.item<double>());
        l_kl.add(vl.kl.item<double>());
      }
    } else {
      torch::autograd::backward(roots, root_grads);
      const double norm = torch::nn::utils::clip_grad_norm_(policy_params, policy_clip);
      require_finite(norm, "the policy gradient's norm", update, last_checkpoint);
      l_grad.add(norm);
      optimizer.step();
    }
    state.update = update;

    l_policy.add(loss.policy);
    l_value.add(loss.value);
    l_entropy.add(loss.entropy);
    l_total.add(loss.total);

    if (update % config.log_interval == 0 || update == config.updates) {
      const double wall = wall_now();
      const double seconds = wall - last_row_wall;
      const double sps = seconds > 0 ? static_cast<double>(state.env_steps - last_row_steps) / seconds : 0.0;
      std::vector<double> row = {static_cast<double>(update),
                                 static_cast<double>(state.env_steps),
                                 wall,
                                 ep_return.mean(),
                                 ep_discounted.mean(),
                                 ep_length.mean(),
                                 sps,
                                 l_policy.mean(),
                                 l_value.mean(),
                                 l_entropy.mean(),
                                 l_total.mean(),
                                 l_grad.mean(),
                                 lr};
      if (vae)
        for (double v : {l_elbo.mean(), l_reward_nll.mean(), l_obs_nll.mean(), l_kl.mean(), l_vae_grad.mean(), vae_lr})
          row.push_back(v);
      metrics.add_row(row);
      const double eta = wall / static_cast<double>(update) * static_cast<double>(config.updates - update);
      const std::string line =
          fmt::format("update {}/{} | env steps {} | SPS {:.0f} | return {:.2f} | entropy {:.3f} | ETA {}", update,
                      config.updates, state.env_steps, sps, ep_return.mean(), l_entropy.mean(), format_duration(eta));
      log->info(line);
      if (terminal) std::fprintf(stderr, "\r\033[K%s", line.c_str());
      summary.final_return = ep_return.mean();
      last_row_wall = wall;
      last_row_steps = state.env_steps;
      for (RunningStats* r : interval) *r = RunningStats();
    }
    if (config.checkpoint_interval > 0 && update % config.checkpoint_interval == 0 && update != config.updates) {
      checkpoint("update_" + std::to_string(update) + ".pt");
      if (buffer) checkpoint("resume.pt");  // where a killed replay run resumes from
    }
    if (options.kill_after_update > 0 && update == options.kill_after_update) {
      spdlog::drop("train");
      summary.interrupted = true;
      summary.updates = state.update;
      return summary;
    }
    const bool stop = (options.stop != nullptr && options.stop->load()) ||
                      (options.stop_after_update > 0 && update == options.stop_after_update);
    if (stop && update != config.updates) {
      checkpoint("resume.pt");
      if (terminal) std::fprintf(stderr, "\n");
      log->info("interrupted after update {} ({} env steps); checkpoint {}; continue with: metarl train --resume {}",
                update, state.env_steps, (run_dir / "checkpoints" / "resume.pt").string(), run_dir.string());
      spdlog::drop("train");
      summary.interrupted = true;
      summary.updates = state.update;
      summary.env_steps = state.env_steps;
      summary.wall_seconds = wall_now();
      return summary;
    }
  }
  if (terminal) std::fprintf(stderr, "\n");
  checkpoint("final.pt");
  // A resume point older than the final checkpoint would only mislead.
  fs::remove(run_dir / "checkpoints" / "resume.pt");
  summary.updates = state.update;
  summary.env_steps = state.env_steps;
  summary.wall_seconds = wall_now();
  log->info("done: {} updates, {} env steps in {:.1f} s; final checkpoint {}", summary.updates, summary.env_steps,
            summary.wall_seconds, (run_dir / "checkpoints" / "final.pt").string());
  spdlog::drop("train");
  return summary;
}

}  // namespace metarl
