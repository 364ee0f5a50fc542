// Training throughput of the real trainer (`metarl::train`, with its metrics and checkpoints)
// for RL² and the predictive agent at the paper's size (256-unit RNN) and at 64 units,
// 16 envs, from initial weights; and, in the same invocation, the frozen Python reference
// (bench/python/rl2_tiger.py, Debian's python3-torch on the same BLAS and one thread) with
// the ratio. FLOPs per update are the matrix-multiply FLOPs of what runs (bench/flop_count.h:
// acting, the update's pass and its backward, the VAE step per VAE batch; element-wise work
// left out), against this core's peak. The plain rows train from initial weights (short
// episodes of an untrained policy); the presets are the shipped configs.
// Run:
//   ./build/bench/bench_train [--updates N] [--repeats R] [--threads T] [--task tiger_s08] [--no-python]
//                             [--no-presets]
// After the RL² table, the presets: configs/paper/oracle/{rl2,predictive}.json (the paper's
// size), configs/tiger_s08/predictive.json (GRU) at 256 and 64 units and
// configs/oracle/predictive.json (GRU, 64 units), each for --updates updates. Against another build, same machine and
// run: bench/compare_train.sh.
#include <sys/resource.h>
#include <torch/torch.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <cstdio>
#include <fstream>
#include <memory>
#include <string>
#include <vector>

#include "agents/policy/reward_onehot.h"
#include "agents/predictive/predictive.h"
#include "agents/predictive/vae_options.h"
#include "agents/trainer/threads.h"
#include "agents/trainer/trainer.h"
#include "core/config.h"
#include "core/system.h"
#include "envs/common/registry.h"
#include "flop_count.h"

namespace {

// The model of what one update multiplies (flop_count.h) for a run's config and task.
metarl::FlopModel flop_model(const metarl::RunConfig& c, const metarl::TaskSpec& spec) {
  metarl::FlopModel m;
  m.predictive = c.agent_kind != "rl2";
  m.gru = c.gru();
  const metarl::RewardOneHot onehot = c.reward_onehot ? metarl::reward_onehot_for(spec) : metarl::RewardOneHot();
  m.input = onehot.output_dim(spec.input_dim());
  if (c.embed_dim > 0) {
    for (int64_t w : {static_cast<int64_t>(spec.obs_dim), static_cast<int64_t>(spec.action.input_width()),
                      static_cast<int64_t>(onehot.enabled() ? onehot.classes() : 1)})
      if (w > 0) m.embed_streams.push_back(w);
    m.embed = c.embed_dim;
  }
  m.hidden = c.hidden_size;
  m.bottleneck = c.bottleneck;
  m.mlp = c.mlp_hidden;
  m.actions = spec.action.discrete ? spec.action.n : spec.action.dim();
  m.policy_obs = m.predictive && c.policy_obs ? spec.obs_dim : 0;
  m.latent = c.bottleneck / 2;
  m.action_width = spec.action.input_width();
  m.decoder_hidden = c.decoder_hidden;
  m.reward_outputs = metarl::decoder_outputs(
      spec.reward_likelihood,
      spec.reward_likelihood == metarl::Likelihood::Categorical ? static_cast<int>(spec.reward_values.size()) : 1);
  m.obs_outputs = metarl::decoder_outputs(
      spec.obs_likelihood, spec.obs_likelihood == metarl::Likelihood::Categorical ? spec.obs_dim + 1 : spec.obs_dim);
  const metarl::VAEOptions vae = metarl::VAEOptions::from(c);
  m.reward_per_action = vae.reward_per_action;
  m.decode_episode = vae.decode_episode;
  m.num_envs = c.num_envs;
  m.replay_batch = vae.buffer_episodes > 0 ? vae.batch_episodes : 0;
  m.vae_steps = vae.steps_per_update;
  m.joint = c.kind.policy_gradient_to_encoder;
  return m;
}

// Single-precision FLOPs per cycle of one core: two 8-wide FMA pipes with AVX2/FMA.
double peak_flops_one_core() {
  std::ifstream cpu("/proc/cpuinfo");
  std::string line;
  double mhz = 0;
  bool fma = false;
  while (std::getline(cpu, line)) {
    if (mhz == 0 && line.rfind("cpu MHz", 0) == 0) mhz = std::stod(line.substr(line.find(':') + 1));
    if (line.rfind("flags", 0) == 0) fma = line.find(" fma") != std::string::npos;
  }
  return mhz * 1e6 * (fma ? 32.0 : 8.0);
}

struct PythonResult {
  bool ok = false;
  double updates_per_s = 0, env_steps_per_s = 0, steps_per_episode = 0;
};

PythonResult run_python(const std::string& python, int hidden, int64_t updates) {
  const std::string script = std::string(METARL_SOURCE_DIR) + "/bench/python/rl2_tiger.py";
  const std::string cmd = "OPENBLAS_NUM_THREADS=1 OMP_NUM_THREADS=1 " + python + " " + script + " --hidden " +
                          std::to_string(hidden) + " --updates " + std::to_string(updates) + " 2>&1";
  PythonResult r;
  std::unique_ptr<FILE, int (*)(FILE*)> pipe(popen(cmd.c_str(), "r"), pclose);
  if (!pipe) return r;
  std::string out;
  char buf[4096];
  while (fgets(buf, sizeof buf, pipe.get())) out += buf;
  try {
    const auto j = metarl::json::parse(out.substr(out.rfind('{')));
    r.updates_per_s = j.at("updates_per_s").get<double>();
    r.env_steps_per_s = j.at("env_steps_per_s").get<double>();
    r.steps_per_episode = j.at("env_steps").get<double>() / (16.0 * j.at("updates").get<double>());
    r.ok = true;
  } catch (const std::exception&) {
    std::fprintf(stderr, "python reference failed (%s):\n%s\n", cmd.c_str(), out.c_str());
  }
  return r;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"RL2 and predictive training throughput, against the Python reference"};
  int64_t updates = 2000;
  int threads = 1;
  std::string task = "tiger_s08", python = "/usr/bin/python3";
  bool no_python = false;
  int repeats = 3;
  app.add_option("--updates", updates, "Updates per measurement");
  app.add_option("--threads", threads, "LibTorch (and BLAS) threads");
  app.add_option("--task", task, "Task (the Python reference exists for tiger_s08 only)");
  app.add_option("--python", python, "Python with Debian's python3-torch");
  app.add_flag("--no-python", no_python, "Skip the Python reference");
  bool no_presets = false;
  app.add_flag("--no-presets", no_presets, "Skip the shipped-config presets (paper oracle, tiger_s08 GRU predictive)");
  app.add_option("--repeats", repeats, "Alternating C++/Python RL² pairs per size (medians reported)")
      ->check(CLI::PositiveNumber);
  CLI11_PARSE(app, argc, argv);
  metarl::configure_threads(threads);
  const double peak = peak_flops_one_core() * threads;
  const auto spec = metarl::make_task(task)->spec();
  std::printf("BLAS: %s | threads %d | task %s | 16 envs | %lld updates per row | peak %.1f GFLOP/s (fp32)\n",
              metarl::loaded_blas().c_str(), threads, task.c_str(), static_cast<long long>(updates), peak / 1e9);
  std::printf("%-11s %-7s %12s %11s %9s %9s %13s %9s\n", "agent", "hidden", "env_steps/s", "updates/s", "seconds",
              "steps/ep", "MFLOP/update", "of peak");
  struct CppResult {
    double steps_per_s, updates_per_s, seconds, steps_per_episode;
    metarl::FlopModel model;
    double flops_per_update() const { return metarl::flops_per_update(model, steps_per_episode); }
  };
  auto run_config = [&](const metarl::RunConfig& config) {
    const auto spec = metarl::make_task(config.task)->spec();
    const auto dir = std::filesystem::temp_directory_path() / ("metarl_bench_" + std::to_string(::getpid()));
    std::filesystem::remove_all(dir);
    const auto s = metarl::train(config, dir);
    std::filesystem::remove_all(dir);
    return CppResult{s.env_steps / s.wall_seconds, s.updates / s.wall_seconds, s.wall_seconds,
                     static_cast<double>(s.env_steps) / (static_cast<double>(config.num_envs) * s.updates),
                     flop_model(config, spec)};
  };
  auto run_cpp = [&](const std::string& kind, int hidden) {
    metarl::json user = {
        {"task", task},
        {"agent", {{"kind", kind}, {"hidden_size", hidden}, {"bottleneck", 4}}},
        {"train", {{"updates", updates}, {"num_envs", 16}, {"log_interval", updates}, {"checkpoint_interval", 0}}},
        {"threads", threads}};
    return run_config(metarl::RunConfig::from_json(user, "bench"));
  };
  auto print_cpp = [&](const char* kind, int hidden, const CppResult& r, const char* note) {
    std::printf("%-11s %-7d %12.0f %11.1f %9.2f %9.2f %13.3f %8.2f%% %s\n", kind, hidden, r.steps_per_s,
                r.updates_per_s, r.seconds, r.steps_per_episode, r.flops_per_update() / 1e6,
                100 * r.flops_per_update() * r.updates_per_s / peak, note);
  };
  auto median = [](std::vector<double> v) {
    std::sort(v.begin(), v.end());
    return v[v.size() / 2];
  };
  const bool with_python = !no_python && task == "tiger_s08";
  struct Comparison {
    int hidden;
    PythonResult python;
    double ratio_updates, ratio_steps;
  };
  std::vector<Comparison> comparisons;
  for (int hidden : {256, 64}) {
    // The C++ and Python runs alternate, so a slow spell of a shared machine hits both; the
    // median of the per-pair ratios is reported.
    std::vector<double> ru, rs;
    std::vector<CppResult> cpp;
    std::vector<PythonResult> py;
    for (int r = 0; r < repeats; ++r) {
      cpp.push_back(run_cpp("rl2", hidden));
      if (!with_python) continue;
      py.push_back(run_python(python, hidden, updates));
      if (!py.back().ok) return 1;
      ru.push_back(cpp.back().updates_per_s / py.back().updates_per_s);
      rs.push_back(cpp.back().steps_per_s / py.back().env_steps_per_s);
    }
    std::sort(cpp.begin(), cpp.end(),
              [](const CppResult& a, const CppResult& b) { return a.updates_per_s < b.updates_per_s; });
    // (No plain predictive row: from initial weights its episodes are an untrained policy's
    // one or two steps, a workload no run has; the presets below are the predictive rows.)
    print_cpp("rl2", hidden, cpp[cpp.size() / 2], repeats > 1 ? "(median)" : "");
    if (with_python) {
      std::sort(py.begin(), py.end(),
                [](const PythonResult& a, const PythonResult& b) { return a.updates_per_s < b.updates_per_s; });
      comparisons.push_back({hidden, py[py.size() / 2], median(ru), median(rs)});
    }
  }
  if (with_python) {
    std::printf(
        "\nPython reference (bench/python/rl2_tiger.py, %s, OPENBLAS_NUM_THREADS=1, 1 thread), RL² only,\n"
        "%d alternating C++/Python pairs, medians:\n",
        python.c_str(), repeats);
    std::printf("%-7s %12s %11s %9s %22s %22s\n", "hidden", "env_steps/s", "updates/s", "steps/ep",
                "C++/Python updates/s", "C++/Python steps/s");
    for (const Comparison& c : comparisons)
      std::printf("%-7d %12.0f %11.1f %9.2f %21.2fx %21.2fx\n", c.hidden, c.python.env_steps_per_s,
                  c.python.updates_per_s, c.python.steps_per_episode, c.ratio_updates, c.ratio_steps);
  }
  if (!no_presets) {
    std::printf("\nPresets (shipped configs, %lld updates each):\n", static_cast<long long>(updates));
    struct Preset {
      const char* label;
      const char* config;
      int hidden;  // 0: the config's own
    };
    for (const Preset& p : {Preset{"paper-oracle", "configs/paper/oracle/rl2.json", 0},
                            Preset{"paper-oracle", "configs/paper/oracle/predictive.json", 0},
                            Preset{"s08-gru", "configs/tiger_s08/predictive.json", 256},
                            Preset{"s08-gru", "configs/tiger_s08/predictive.json", 64},
                            Preset{"oracle-gru", "configs/oracle/predictive.json", 0}}) {
      metarl::json user = metarl::load_json_file(std::string(METARL_SOURCE_DIR) + "/" + p.config);
      user["train"]["updates"] = updates;
      user["train"]["log_interval"] = updates;
      user["train"]["checkpoint_interval"] = 0;
      user["threads"] = threads;
      if (p.hidden > 0) user["agent"]["hidden_size"] = p.hidden;
      const auto config = metarl::RunConfig::from_json(user, p.config);
      const std::string label = std::string(p.label) + "/" + config.agent_kind;
      print_cpp(label.c_str(), config.hidden_size, run_config(config), p.config);
    }
  }
  struct rusage ru {};
  getrusage(RUSAGE_SELF, &ru);
  std::printf("peak RSS %.1f MiB\n", ru.ru_maxrss / 1024.0);
  return 0;
}
