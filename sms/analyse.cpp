#include "sms/analyse.h"

#include <spdlog/spdlog.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <sstream>
#include <thread>

#include "agents/trainer/evaluation.h"
#include "agents/trainer/run_agent.h"
#include "agents/trainer/trainer.h"
#include "analysis/options/analysis_options.h"
#include "analysis/pca/pca.h"
#include "analysis/plot/run_plots.h"
#include "analysis/plot/svg_scatter.h"
#include "core/error.h"
#include "core/files.h"
#include "core/run_lock.h"
#include "envs/common/registry.h"
#include "sms/agent_states.h"
#include "sms/simulation.h"

namespace metarl {
namespace fs = std::filesystem;
using json = nlohmann::json;

namespace {

struct AnalysisSettings {
  AnalysisOptions options;  // analysis.*, as configured
  uint64_t seed = 1;        // analysis.seed, or the run's when it is -1
  SimulationSettings simulation;
  json as_json;  // the resolved analysis section, the seed resolved
};

// The analysis's options (analysis/options) as the simulation takes them, the seed resolved.
AnalysisSettings read_settings(const RunConfig& config) {
  AnalysisSettings s;
  s.options = AnalysisOptions::from(config.resolved, config.source);
  const AnalysisOptions& o = s.options;
  s.seed = o.seed < 0 ? config.seed : static_cast<uint64_t>(o.seed);
  MapperSettings& m = s.simulation.mapper;
  m.hidden = o.mapper_hidden;
  m.lr = o.lr;
  m.batch_size = o.batch_size;
  m.max_epochs = o.max_epochs;
  m.patience = o.patience;
  s.simulation.validation_fraction = o.validation_fraction;
  s.as_json = config.resolved.at("analysis");
  s.as_json["seed"] = s.seed;
  s.as_json.erase("workers");  // how fast, not what: results do not depend on it
  return s;
}

// Rows drawn in a picture: all of them, or `limit` evenly spaced.
std::vector<int> picture_rows(int rows, int limit) {
  std::vector<int> out;
  const int n = std::min(rows, limit);
  for (int i = 0; i < n; ++i) out.push_back(static_cast<int>(static_cast<int64_t>(i) * rows / n));
  return out;
}

// How the points of a picture are coloured: by the probability of the second action (two
// actions), the chosen action (more), or the action value (box: the cart's velocity).
void colour_points(ScatterPlot& plot, const TaskSpec& spec, const std::vector<int>& rows,
                   const Eigen::MatrixXf* probabilities, const MachineActions& actions) {
  const ActionSpace& space = spec.action;
  auto name = [&](int a) {
    return a < static_cast<int>(spec.action_names.size()) ? spec.action_names[a] : "action " + std::to_string(a);
  };
  if (!space.discrete) {
    plot.value_label = spec.action_names.empty() ? "action" : spec.action_names[0];
    for (int r : rows) plot.values.push_back(actions.values(r, 0));
  } else if (space.n == 2) {
    plot.value_label = "P(" + name(1) + ")";
    for (int r : rows) plot.values.push_back(probabilities ? (*probabilities)(r, 1) : (actions.index[r] == 1 ? 1 : 0));
  } else {
    for (int a = 0; a < space.n; ++a) plot.category_names.push_back(name(a));
    for (int r : rows) plot.categories.push_back(actions.index[r]);
  }
}

fs::path write_picture(const fs::path& dir, const std::string& file, const std::string& title,
                       const Eigen::MatrixXf& states, const ReferenceSet& test, const Eigen::MatrixXf* probabilities,
                       const MachineActions& actions, int limit) {
  const Pca pca = fit_pca(states.cast<double>(), 2);
  const Eigen::MatrixXd projected = pca.project(states.cast<double>());
  ScatterPlot plot;
  plot.title = title;
  char axis[64];
  std::snprintf(axis, sizeof axis, "PC1 (%.1f%% of variance)", 100 * pca.explained(0));
  plot.x_label = axis;
  std::snprintf(axis, sizeof axis, "PC2 (%.1f%% of variance)", 100 * pca.explained(1));
  plot.y_label = axis;
  const std::vector<int> rows = picture_rows(test.steps(), limit);
  plot.points.resize(static_cast<Eigen::Index>(rows.size()), 2);
  for (size_t i = 0; i < rows.size(); ++i) plot.points.row(static_cast<Eigen::Index>(i)) = projected.row(rows[i]);
  colour_points(plot, test.spec, rows, probabilities, actions);
  plot.trajectory = projected.middleRows(test.episode_start[0], test.length(0));
  const fs::path path = dir / file;
  write_picture_files(path, render_svg(plot));
  return path;
}

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

// What every checkpoint's analysis shares: the run, its settings and the Bayes reference.
// The analysis's maps done of all it will fit, for "map k of N, ETA ..." on each map's line.
struct MapProgress {
  size_t total = 0;
  std::atomic<size_t> done{0};
  std::chrono::steady_clock::time_point start = std::chrono::steady_clock::now();
  std::string finished_one() {
    const size_t k = ++done;
    const double eta = seconds_since(start) / static_cast<double>(k) * static_cast<double>(total - k);
    return "map " + std::to_string(k) + " of " + std::to_string(total) + ", ETA " + format_seconds(eta);
  }
};

struct AnalysisContext {
  const AnalyseRequest& req;
  const RunConfig& config;
  const TaskSpec& spec;
  const AnalysisSettings& settings;
  const ReferenceSet &train, &test;
  const MachineView& bayes;
  const fs::path& out_dir;
  MapProgress& progress;
};

// One checkpoint's four simulations (layer x direction) and its state-space pictures, into
// sms["checkpoints"][key] and sms["pictures"].
void analyse_checkpoint(const std::string& which, const AnalysisContext& c, json& sms) {
  const AnalyseRequest& req = c.req;
  const RunConfig& config = c.config;
  const TaskSpec& spec = c.spec;
  const AnalysisSettings& settings = c.settings;
  const ReferenceSet &train = c.train, &test = c.test;
  const MachineView& bayes = c.bayes;
  const fs::path& out_dir = c.out_dir;
  const RunNetwork loaded = load_run_network(config, req.run_dir, which);
  const RecurrentAgent& net = loaded.net;
  const fs::path& ckpt = loaded.checkpoint;
  const TrainingState& state = loaded.state;
  const AgentStates agent_train = teacher_force(*net, train), agent_test = teacher_force(*net, test);
  const std::string key = file_safe(fs::path(which).stem().string());
  json& result = sms["checkpoints"][key];
  result = json::object();
  sms["checkpoint_info"][key] = {{"path", ckpt.string()}, {"update", state.update}, {"env_steps", state.env_steps}};
  const MachineActions own_actions = greedy_actions(agent_test.policy, net->continuous());
  Eigen::MatrixXf probabilities;
  if (!net->continuous()) {
    probabilities = agent_test.policy;
    for (Eigen::Index r = 0; r < probabilities.rows(); ++r) {
      const Eigen::RowVectorXf e = (probabilities.row(r).array() - probabilities.row(r).maxCoeff()).exp();
      probabilities.row(r) = e / e.sum();
    }
  }
  std::vector<MachineView> meta;
  for (AgentLayer layer : {AgentLayer::Bottleneck, AgentLayer::Recurrent})
    meta.push_back({config.agent_kind + "/" + layer_name(layer), agent_train.layer(layer), agent_test.layer(layer),
                    [&, layer](const Eigen::MatrixXf& states) {
                      return greedy_actions(agent_policy_from(*net, layer, states, test.inputs), net->continuous());
                    }});
  // The four maps of a checkpoint (layer x direction) are independent: fitted side by side,
  // each with its own seed, so the numbers do not depend on the number of workers.
  struct Job {
    AgentLayer layer;
    bool to_bayes;
    uint64_t seed;
    DirectionResult result;
  };
  std::vector<Job> jobs;
  for (AgentLayer layer : {AgentLayer::Bottleneck, AgentLayer::Recurrent})
    for (bool to_bayes : {true, false})
      // Seeded by what it maps, so a checkpoint analysed alone gets the same numbers.
      jobs.push_back(
          {layer,
           to_bayes,
           stream_seed(settings.seed,
                       "sms_mapper/" + key + "/" + layer_name(layer) + (to_bayes ? "/to_bayes" : "/from_bayes"), 0),
           {}});
  std::atomic<size_t> next{0};
  std::vector<std::string> failures(jobs.size());
  auto worker = [&] {
    for (size_t j = next++; j < jobs.size(); j = next++) {
      Job& job = jobs[j];
      try {
        const auto t0 = std::chrono::steady_clock::now();
        SimulationSettings sim = settings.simulation;
        sim.mapper.seed = job.seed;
        const MachineView& m = meta[job.layer == AgentLayer::Bottleneck ? 0 : 1];
        job.result = job.to_bayes ? simulate(m, bayes, train, test, sim) : simulate(bayes, m, train, test, sim);
        const DirectionResult& r = job.result;
        spdlog::info("  {} {} {}: D_s {:.4f} (raw {:.4g}) D_o {:.4f} disagreement {:.3f} | {} epochs, {:.1f} s | {}",
                     key, layer_name(job.layer), job.to_bayes ? "meta_to_bayes" : "bayes_to_meta", r.state.normalized,
                     r.state.mse, r.output.D_o, r.output.disagreement, r.fit.epochs, seconds_since(t0),
                     c.progress.finished_one());
      } catch (const std::exception& e) {
        failures[j] = e.what();
      }
    }
  };
  std::vector<std::thread> pool;
  for (int w = 0; w < std::min<int>(settings.options.workers, static_cast<int>(jobs.size())); ++w)
    pool.emplace_back(worker);
  for (auto& t : pool) t.join();
  for (const std::string& f : failures)
    if (!f.empty()) throw Error("analyse " + req.run_dir.string() + ", checkpoint " + which + ": " + f);
  for (const Job& job : jobs)
    result[layer_name(job.layer)][job.to_bayes ? "meta_to_bayes" : "bayes_to_meta"] = to_json(job.result);
  for (AgentLayer layer : {AgentLayer::Bottleneck, AgentLayer::Recurrent}) {
    const std::string lname = layer_name(layer);
    const std::string file = "state_space_" + key + "_" + lname + ".svg";
    const fs::path pic = write_picture(
        out_dir, file, config.agent_kind + " " + lname + ", " + key + " (" + spec.id + ")", agent_test.layer(layer),
        test, net->continuous() ? nullptr : &probabilities, own_actions, settings.options.picture_points);
    sms["pictures"][key + "/" + lname] = fs::relative(pic, req.run_dir).string();
  }
}

// What the reference sets and the agent's states hold at once, from the sizes alone: per step
// the Bayes state (doubles), the inputs, both layers of a checkpoint (floats), and the mapping
// data made of them (about as much again).
ResourceEstimate analysis_memory(const AnalysisSettings& s, const RunConfig& config, const Task& task) {
  const TaskSpec& spec = task.spec();
  const double steps = static_cast<double>(s.options.train_episodes + s.options.test_episodes) * spec.horizon;
  const double belief = static_cast<double>(task.make_filter()->belief().size()) + 2;
  const double inputs = spec.obs_dim + std::max(spec.action.n, spec.action.dim()) + 2.0;
  const double layers = 2.0 * (config.hidden_size + 2.0 * config.bottleneck);
  const double per_step = 2 * (8 * belief + 4 * inputs + 4 * layers);
  return {steps * per_step, 0,
          "(" + std::to_string(s.options.train_episodes) + " + " + std::to_string(s.options.test_episodes) +
              " episodes) x " + std::to_string(spec.horizon) + " steps x " + format_bytes(per_step) + " a step"};
}

}  // namespace

json run_analysis(const AnalyseRequest& req) {
  const auto t_start = std::chrono::steady_clock::now();
  const fs::path config_path = req.run_dir / "config.json";
  json user = load_run_config_json(req.run_dir);
  const RunLock lock(req.run_dir, "analyse");  // the analysis is written into the run directory
  for (const auto& o : req.overrides) {
    if (o.rfind("analysis.", 0) != 0)
      throw Error("analyse: --set " + o + ": only analysis.* keys can be changed for an analysis");
    run_config_schema().apply_override(user, o);
  }
  const RunConfig config = RunConfig::from_json(user, config_path.string());
  const AnalysisSettings settings = read_settings(config);
  const auto task = make_task(config.task);
  const TaskSpec& spec = task->spec();

  auto solvers = task->make_solvers();
  if (solvers.empty()) {
    const std::string why = spec.id +
                            " has no Bayes-optimal solver; state machine simulation and the state-space pictures "
                            "compare the agent with one, so the analysis is skipped (nothing written)";
    spdlog::warn("analyse {}: {}", req.run_dir.string(), why);
    return {{"skipped", why}};
  }
  std::shared_ptr<BayesSolver> solver = std::move(solvers.front());
  check_resources(analysis_memory(settings, config, *task), "the analysis of " + req.run_dir.string());
  solve_within_limits(*solver, spec.id);
  const ReferenceSet train =
      collect_reference(*task, solver, settings.options.train_episodes, settings.seed, "sms_train");
  const ReferenceSet test = collect_reference(*task, solver, settings.options.test_episodes, settings.seed, "sms_test");
  spdlog::info("analyse {}: Bayes reference ({}) {} training episodes ({} steps), {} test episodes ({} steps)",
               req.run_dir.string(), solver->name(), train.episodes(), train.steps(), test.episodes(), test.steps());

  const fs::path out_dir = req.run_dir / "analysis";
  fs::create_directories(out_dir);
  const fs::path sms_path = out_dir / "sms.json";
  json sms;
  if (fs::exists(sms_path)) {
    // Keep other checkpoints' results only when they were measured the same way.
    try {
      const json old = load_json_file(sms_path.string());
      if (old.value("format_version", 0) == kSmsFormatVersion && old.value("settings", json()) == settings.as_json)
        sms = old;
      else
        spdlog::warn("{}: other settings or format; replacing it", sms_path.string());
    } catch (const Error& e) {
      spdlog::warn("{}: unreadable ({}); replacing it", sms_path.string(), e.what());
    }
  }
  sms["format_version"] = kSmsFormatVersion;
  sms["run"] = req.run_dir.string();
  sms["task"] = spec.id;
  sms["agent"] = config.agent_kind;
  sms["bayes_solver"] = solver->name();
  sms["settings"] = settings.as_json;
  sms["bayes_state"] = settings.options.bayes_steps_to_go ? "belief_and_steps_to_go" : "belief";
  sms["bayes_state_columns"] = "belief (" + std::to_string(train.belief_dim()) + " entries)" +
                               (settings.options.bayes_steps_to_go ? ", then steps-to-go / horizon" : " alone");
  sms["box_action_tolerance"] = kBoxActionTolerance;
  sms["samples"] = {{"train_episodes", train.episodes()},
                    {"train_steps", train.steps()},
                    {"test_episodes", test.episodes()},
                    {"test_steps", test.steps()}};
  if (!sms.contains("checkpoints")) sms["checkpoints"] = json::object();
  if (!sms.contains("checkpoint_info")) sms["checkpoint_info"] = json::object();
  if (!sms.contains("pictures")) sms["pictures"] = json::object();

  const MachineView bayes = bayes_machine_view(*solver, train, test, settings.options.bayes_steps_to_go);
  const fs::path bayes_picture = write_picture(
      out_dir, "state_space_bayes.svg", "Bayes-optimal belief (" + spec.id + ")", test.bayes_states.cast<float>(), test,
      nullptr, test.bayes_actions, settings.options.picture_points);
  sms["pictures"]["bayes"] = fs::relative(bayes_picture, req.run_dir).string();

  MapProgress progress;
  progress.total = 4 * req.checkpoints.size();  // layer x direction per checkpoint
  const AnalysisContext context{req, config, spec, settings, train, test, bayes, out_dir, progress};
  for (const std::string& which : req.checkpoints) analyse_checkpoint(which, context, sms);
  sms["seconds"] = seconds_since(t_start);
  write_file_atomic(sms_path, sms.dump(2) + "\n");
  return sms;
}

std::string sms_bayes_state(const json& sms) {
  if (!sms.is_object() || !sms.contains("bayes_state")) return "belief_and_steps_to_go";
  const json& field = sms["bayes_state"];
  if (!field.is_string()) throw Error("sms.json: key 'bayes_state': expected a string, got " + field.dump());
  const std::string s = field.get<std::string>();
  if (s == "belief" || s == "belief_and_steps_to_go") return s;
  if (s.find("steps-to-go") != std::string::npos) return "belief_and_steps_to_go";
  if (s.size() >= 5 && s.compare(s.size() - 5, 5, "alone") == 0) return "belief";
  throw Error("sms.json: key 'bayes_state': \"" + s +
              "\" names no Bayes state (expected \"belief\" or "
              "\"belief_and_steps_to_go\")");
}

std::string format_sms_summary(const json& sms) {
  std::ostringstream s;
  char line[256];
  s << "state machine simulation: " << sms.at("task").get<std::string>() << " | agent "
    << sms.at("agent").get<std::string>() << " | Bayes " << sms.at("bayes_solver").get<std::string>() << " | test "
    << sms.at("samples").at("test_episodes") << " episodes (" << sms.at("samples").at("test_steps") << " steps)\n";
  // D_s and D_o in units of 1e-2, as docs/results.md and the sweep reports print them (sms.json
  // keeps the fractions).
  auto num = [](const json& v) {
    return v.is_null() ? std::string("   n/a") : [&] {
      char b[32];
      std::snprintf(b, sizeof b, "%6.2f", 100 * v.get<double>());
      return std::string(b);
    }();
  };
  s << "  (D_s, D_o and D_s(belief) in units of 1e-2; D_s_raw unnormalized; disagreement a fraction of steps)\n";
  for (const auto& [ckpt, layers] : sms.at("checkpoints").items()) {
    s << "  checkpoint " << ckpt << "\n";
    std::snprintf(line, sizeof line, "    %-11s %-14s %8s %10s %9s %12s %11s\n", "layer", "direction", "D_s", "D_s_raw",
                  "D_o", "disagreement", "D_s(belief)");
    s << line;
    for (const auto& [layer, dirs] : layers.items())
      for (const auto& [dir, r] : dirs.items()) {
        std::snprintf(line, sizeof line, "    %-11s %-14s %8s %10.4g %9.2f %12.3f %11s\n", layer.c_str(), dir.c_str(),
                      num(r.at("D_s")).c_str(), r.at("D_s_raw").get<double>(), 100 * r.at("D_o").get<double>(),
                      r.at("disagreement").get<double>(),
                      r.contains("D_s_belief") ? num(r.at("D_s_belief")).c_str() : "-");
        s << line;
      }
  }
  return s.str();
}

}  // namespace metarl
