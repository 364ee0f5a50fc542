// The `metarl` executable: one class per subcommand (its options, then what it runs: one
// library call, then the printing); main parses and dispatches. User errors (metarl::Error,
// bad arguments) exit 2; internal errors exit 1.
#include <spdlog/sinks/stdout_sinks.h>
#include <spdlog/spdlog.h>

#include <CLI/CLI.hpp>
#include <cstdio>
#include <iostream>

#include "agents/trainer/evaluation.h"
#include "agents/trainer/run_config.h"
#include "agents/trainer/threads.h"
#include "agents/trainer/trainer.h"
#include "analysis/plot/run_plots.h"
#include "analysis/report/bayes_report.h"
#include "app/cli/build_identity.h"
#include "app/cli/sweep_run.h"
#include "app/sweep/archive.h"
#include "app/sweep/report.h"
#include "app/sweep/sweep.h"
#include "core/error.h"
#include "core/files.h"
#include "core/run_lock.h"
#include "core/system.h"
#include "envs/common/registry.h"
#include "sms/analyse.h"

namespace fs = std::filesystem;
using metarl::json;

namespace {

// CLI11's PositiveNumber prints its range as 0 to 1.79e308 written out in full.
const CLI::Validator kPositiveCount(
    [](std::string& text) {
      char* end = nullptr;
      const long long v = std::strtoll(text.c_str(), &end, 10);
      if (text.empty() || *end != '\0' || v < 1) return "expected a whole number >= 1, got '" + text + "'";
      return std::string();
    },
    "INT >= 1");

void print_eval(const json& r) {
  std::printf("task %s | agent %s | checkpoint %s | %lld episodes\n", r["task"].get<std::string>().c_str(),
              r["agent"].get<std::string>().c_str(),
              r["checkpoint"].is_null() ? "-" : r["checkpoint"].get<std::string>().c_str(),
              static_cast<long long>(r["episodes"].get<int64_t>()));
  std::printf("  episode return (sampled)  %9.3f ± %.3f\n", r["return_mean"].get<double>(),
              r["return_sem"].get<double>());
  std::printf("  episode return (greedy)   %9.3f ± %.3f\n", r["greedy_return_mean"].get<double>(),
              r["greedy_return_sem"].get<double>());
  std::printf("  discounted return         %9.3f ± %.3f\n", r["discounted_return_mean"].get<double>(),
              r["discounted_return_sem"].get<double>());
  if (r["bayes_return"].is_null()) {
    std::printf("  Bayes-optimal             skipped: %s\n", r["bayes_skipped"].get<std::string>().c_str());
    std::printf("  random policy             %9.3f ± %.3f\n", r["random_return"].get<double>(),
                r["random_return_sem"].get<double>());
  } else {
    std::printf("  Bayes-optimal (%s)  return %.3f ± %.3f, value %.4f\n", r["bayes_solver"].get<std::string>().c_str(),
                r["bayes_return"].get<double>(), r["bayes_return_sem"].get<double>(), r["bayes_value"].get<double>());
    std::printf("  random policy             %9.3f ± %.3f\n", r["random_return"].get<double>(),
                r["random_return_sem"].get<double>());
    std::printf("  normalized score          %9.4f ± %.4f\n", r["normalized_score"].get<double>(),
                r["normalized_score_sem"].get<double>());
    std::printf("  gap to Bayes              %9.3f  (95%% CI %.3f .. %.3f, %s)\n", r["gap_to_bayes"].get<double>(),
                r["gap_to_bayes_ci95"][0].get<double>(), r["gap_to_bayes_ci95"][1].get<double>(),
                r["gap_to_bayes_paired"].get<bool>() ? "paired by episode" : "unpaired");
  }
  if (r.contains("return_cv_mean"))
    std::printf("  return, control variate   %9.3f ± %.3f  (exact Bayes return %.3f minus the paired gap)\n",
                r["return_cv_mean"].get<double>(), r["return_cv_sem"].get<double>(),
                r["bayes_expected_return"].get<double>());
  if (r["solved"].is_null())
    std::printf("  solved                    (no threshold for this task)\n");
  else
    std::printf("  solved                    %s (threshold %.1f)\n", r["solved"].get<bool>() ? "yes" : "no",
                r["solved_threshold"].get<double>());
}

std::string default_run_dir(const metarl::RunConfig& c) {
  std::string task = c.task.is_string() ? c.task.get<std::string>() : "task";
  std::string safe;
  for (char ch : task) safe += std::isalnum(static_cast<unsigned char>(ch)) ? ch : '_';
  return "runs/" + safe + "-" + c.agent_kind + "-seed" + std::to_string(c.seed);
}

// `metarl train`: a config (or a run to resume) into a run directory.
class TrainCommand {
 public:
  explicit TrainCommand(CLI::App& app) {
    cmd_ = app.add_subcommand("train", "Train an agent from a JSON config into a run directory");
    auto* config_opt = cmd_->add_option("--config", config_path, "JSON config file");
    auto* resume_opt = cmd_->add_option("--resume", resume_dir,
                                        "Continue the interrupted run in this directory from its newest checkpoint "
                                        "(with --set train.updates=N: extend it to N updates)");
    config_opt->excludes(resume_opt);
    auto* out_opt = cmd_->add_option("--out", out_dir, "Run directory (default runs/<task>-<agent>-seed<seed>)");
    cmd_->add_option("--set", overrides,
                     "Override a config key: key.path=value (repeatable; with --resume only train.updates=N)");
    resume_opt->excludes(out_opt);
    cmd_->add_flag("--allow-config-change", allow_config_change,
                   "With --resume: continue although config.json was edited since the checkpoint (refused otherwise)");
  }
  bool chosen() const { return cmd_->parsed(); }
  int run() const {
    if (config_path.empty() == resume_dir.empty())
      throw metarl::Error("train: give exactly one of --config FILE or --resume RUN_DIR");
    metarl::TrainOptions options;
    options.build = metarl::build_identity();
    if (allow_config_change && resume_dir.empty())
      throw metarl::Error("train: --allow-config-change goes with --resume RUN_DIR");
    options.allow_config_change = allow_config_change;
    fs::path dir;
    json user;
    std::string source;
    if (!resume_dir.empty()) {
      dir = resume_dir;
      source = (dir / "config.json").string();
      if (!fs::exists(source))
        throw metarl::Error("cannot resume " + dir.string() + ": it holds no run (no config.json)");
      user = metarl::load_saved_config(source);
      options.resume = true;
      for (const auto& o : overrides) {  // extending: the run's length is all that may change
        if (o.rfind("train.updates=", 0) != 0)
          throw metarl::Error("train --resume: only --set train.updates=N (extending the run) is allowed, not --set " +
                              o);
        metarl::run_config_schema().apply_override(user, o);
        options.extend = true;
      }
    } else {
      source = config_path;
      user = metarl::load_json_file(config_path);
      if (!user.is_object())
        throw metarl::Error(config_path + ": a config must be a JSON object, got " + std::string(user.type_name()));
      for (const auto& o : overrides) metarl::run_config_schema().apply_override(user, o);
    }
    const auto cfg = metarl::RunConfig::from_json(user, source);
    metarl::configure_threads(cfg.threads);
    if (dir.empty()) dir = out_dir.empty() ? default_run_dir(cfg) : out_dir;
    spdlog::info("run directory: {}", dir.string());
    metarl::install_stop_handlers();
    options.stop = &metarl::stop_requested();
    const auto summary = metarl::train(cfg, dir, options);
    if (summary.interrupted) {
      std::printf(
          "interrupted after %lld updates (%lld env steps); checkpoint %s\ncontinue with: metarl train --resume %s\n",
          static_cast<long long>(summary.updates), static_cast<long long>(summary.env_steps),
          (dir / "checkpoints" / "resume.pt").string().c_str(), dir.string().c_str());
      return 128 + metarl::received_stop_signal();
    }
    std::printf("trained %lld updates (%lld env steps) in %.1f s; last logged return %.3f\nrun: %s\n",
                static_cast<long long>(summary.updates), static_cast<long long>(summary.env_steps),
                summary.wall_seconds, summary.final_return, dir.string().c_str());
    return 0;
  }

 private:
  CLI::App* cmd_ = nullptr;
  std::string config_path, out_dir;
  std::vector<std::string> overrides;
  std::string resume_dir;
  bool allow_config_change = false;
};

// `metarl eval`: a run's checkpoint, or a reference agent, against the references.
class EvalCommand {
 public:
  explicit EvalCommand(CLI::App& app) {
    cmd_ = app.add_subcommand("eval", "Evaluate a run's checkpoint (or the bayes/random agent) against the references");
    cmd_->add_option("--run", run_dir, "Run directory to evaluate");
    cmd_->add_option("--checkpoint", checkpoint, "untrained | final | update_N | PATH (default final)");
    cmd_->add_option("--task", eval_task, "Task to evaluate on (default: the run's task)");
    cmd_->add_option("--episodes", episodes, "Evaluation episodes (default: the run's eval.episodes, 50000)")
        ->check(kPositiveCount);
    cmd_->add_option("--agent", agent, "Evaluate a reference agent instead of a run: bayes | random")
        ->check(CLI::IsMember({"bayes", "random"}));
    cmd_->add_option("--seed", eval_seed, "Seed for a reference agent's evaluation (a run uses its own)");
    cmd_->add_flag("--json", eval_json, "Print the result as one JSON object");
    cmd_->add_flag("--force", eval_force, "Replace an earlier result of more episodes in the same file");
  }
  bool chosen() const { return cmd_->parsed(); }
  int run() const {
    metarl::EvalRequest req;
    req.force = eval_force;
    if (run_dir.empty() == agent.empty())
      throw metarl::Error("eval: give exactly one of --run DIR or --agent bayes|random");
    req.run_dir = run_dir;
    req.checkpoint = checkpoint;
    if (!eval_task.empty()) req.task = eval_task;
    if (episodes > 0) req.episodes = episodes;
    req.reference_agent = agent;
    req.seed = eval_seed;
    if (!run_dir.empty()) {
      const fs::path cfg_path = fs::path(run_dir) / "config.json";
      if (fs::exists(cfg_path))
        metarl::configure_threads(
            metarl::RunConfig::from_json(metarl::load_saved_config(cfg_path.string()), cfg_path.string()).threads);
    }
    fs::path written;
    const json r = metarl::run_evaluation(req, &written);
    if (eval_json)
      std::cout << r.dump(2) << "\n";
    else
      print_eval(r);
    if (!written.empty()) spdlog::info("wrote {}", written.string());
    return 0;
  }

 private:
  CLI::App* cmd_ = nullptr;
  std::string run_dir, checkpoint = "final", eval_task, agent;
  int64_t episodes = 0;
  uint64_t eval_seed = 1;
  bool eval_json = false, eval_force = false;
};

// `metarl analyse`: state machine simulation of a run.
class AnalyseCommand {
 public:
  explicit AnalyseCommand(CLI::App& app) {
    cmd_ = app.add_subcommand(
        "analyse", "State machine simulation of a run against the Bayes-optimal agent, and state-space pictures");
    cmd_->add_option("--run", analyse_run, "Run directory to analyse")->required();
    cmd_->add_option("--checkpoint", analyse_checkpoints,
                     "untrained | final | update_N | PATH (repeatable; default: untrained and final)");
    cmd_->add_option("--set", analyse_overrides, "Override an analysis setting: analysis.key=value (repeatable)");
    cmd_->add_flag("--json", analyse_json, "Print analysis/sms.json instead of the summary");
  }
  bool chosen() const { return cmd_->parsed(); }
  int run() const {
    const fs::path cfg_path = fs::path(analyse_run) / "config.json";
    if (fs::exists(cfg_path))
      metarl::configure_threads(
          metarl::RunConfig::from_json(metarl::load_saved_config(cfg_path.string()), cfg_path.string()).threads);
    metarl::AnalyseRequest req;
    req.run_dir = analyse_run;
    if (!analyse_checkpoints.empty()) req.checkpoints = analyse_checkpoints;
    req.overrides = analyse_overrides;
    const json r = metarl::run_analysis(req);
    if (analyse_json)
      std::cout << r.dump(2) << "\n";
    else if (r.contains("skipped"))
      std::cout << "analysis skipped: " << r["skipped"].get<std::string>() << "\n";
    else
      std::cout << metarl::format_sms_summary(r);
    if (r.contains("skipped")) return 0;
    spdlog::info("wrote {}", (fs::path(analyse_run) / "analysis" / "sms.json").string());
    for (const auto& [name, file] : r["pictures"].items())
      spdlog::info("wrote {} ({})", (fs::path(analyse_run) / file.get<std::string>()).string(), name);
    return 0;
  }

 private:
  CLI::App* cmd_ = nullptr;
  std::string analyse_run;
  std::vector<std::string> analyse_checkpoints, analyse_overrides;
  bool analyse_json = false;
};

// `metarl bayes`: a task's Bayes-optimal agents and their returns.
class BayesCommand {
 public:
  explicit BayesCommand(CLI::App& app) {
    cmd_ = app.add_subcommand("bayes", "Solve a task's Bayes-optimal agent and estimate its returns");
    cmd_->add_option("--task", bayes_task, "Task id or task string, e.g. tiger_s08 or tiger(accuracy=0.7)")->required();
    cmd_->add_option("--episodes", bayes_episodes, "Monte Carlo episodes per policy")->check(kPositiveCount);
    cmd_->add_option("--seed", bayes_seed, "Seed of the evaluation stream");
    cmd_->add_flag("--json", bayes_json, "Print the result as one JSON object");
  }
  bool chosen() const { return cmd_->parsed(); }
  int run() const {
    const auto task = metarl::make_task(bayes_task);
    const json r = metarl::bayes_report(*task, bayes_episodes, bayes_seed);
    if (bayes_json)
      std::cout << r.dump(2) << "\n";
    else
      std::cout << metarl::format_bayes_report(r);
    return 0;
  }

 private:
  CLI::App* cmd_ = nullptr;
  std::string bayes_task;
  int64_t bayes_episodes = 20000;
  uint64_t bayes_seed = 1;
  bool bayes_json = false;
};

// `metarl tasks`: the registered task families and variants.
class TasksCommand {
 public:
  explicit TasksCommand(CLI::App& app) {
    cmd_ = app.add_subcommand("tasks", "List the registered task families, parameters and variant ids");
    cmd_->add_flag("--variants", variants_only, "Print only the variant ids, one per line");
  }
  bool chosen() const { return cmd_->parsed(); }
  int run() const {
    if (variants_only) {
      for (const auto& v : metarl::task_variants()) std::printf("%s\n", v.id.c_str());
      return 0;
    }
    for (const auto& f : metarl::task_families()) {
      std::printf("%s: %s\n", f.name.c_str(), f.help.c_str());
      for (const auto& p : f.params)
        std::printf("  %-10s default %-6s %s\n", p.name.c_str(),
                    p.default_value.is_null() ? "(required)" : p.default_value.dump().c_str(), p.help.c_str());
    }
    std::printf("variants:\n");
    for (const auto& v : metarl::task_variants()) std::printf("  %-12s = %s\n", v.id.c_str(), v.task_string.c_str());
    return 0;
  }

 private:
  CLI::App* cmd_ = nullptr;
  bool variants_only = false;
};

// `metarl sweep`: a sweep on the local pool or as a Slurm job array.
class SweepCommand {
 public:
  explicit SweepCommand(CLI::App& app) {
    cmd_ = app.add_subcommand(
        "sweep", "Run a sweep (a base config and axes, as JSON) on a local pool of workers or as a Slurm job array");
    cmd_->add_option("--spec", sweep_spec, "Sweep file (JSON)")->required();
    cmd_->add_option("--backend", sweep_backend, "local | slurm (default local)")
        ->check(CLI::IsMember({"local", "slurm"}));
    cmd_->add_option("--jobs", sweep_jobs, "Local backend: worker processes (default 1)")->check(kPositiveCount);
    cmd_->add_option("--out", sweep_out, "Sweep directory (default runs/sweeps/<name>)");
    cmd_->add_flag("--dry-run", sweep_dry_run, "Slurm backend: print the batch script, submit nothing");
    cmd_->add_flag("--wait", sweep_wait, "Slurm backend: return when the job array has finished (sbatch --wait)");
    cmd_->add_flag("--status", sweep_status, "Print each run's status and do nothing else");
    cmd_->add_option("--restore", sweep_restore,
                     "First copy in the finished runs kept in ARCHIVE by `metarl report --archive-runs` "
                     "(results only, no checkpoints): they count as done");
  }
  bool chosen() const { return cmd_->parsed(); }
  int run() const {
    metarl::SweepSpec spec = metarl::load_sweep_spec(sweep_spec);
    const fs::path dir = sweep_out.empty() ? fs::path("runs") / "sweeps" / spec.name : fs::path(sweep_out);
    if (!sweep_restore.empty()) restore(spec, dir);
    metarl::bind_sweep_dir(spec, dir);
    const fs::path self = fs::read_symlink("/proc/self/exe");
    std::vector<int> todo;
    for (size_t i = 0; i < spec.runs.size(); ++i)
      if (metarl::run_status(spec, dir, spec.runs[i]) != metarl::RunStatus::Done) todo.push_back(static_cast<int>(i));
    if (sweep_status) {
      for (size_t i = 0; i < spec.runs.size(); ++i)
        std::printf("%3zu  %-8s %s\n", i, metarl::status_name(metarl::run_status(spec, dir, spec.runs[i])),
                    spec.runs[i].name.c_str());
      std::printf("%zu runs, %zu done, in %s\n", spec.runs.size(), spec.runs.size() - todo.size(),
                  dir.string().c_str());
    } else if (sweep_backend == "slurm" && sweep_dry_run) {
      std::cout << metarl::slurm_script(spec, dir, self, todo);
    } else if (sweep_backend == "slurm") {
      metarl::prepare_sweep_dir(spec, dir);
      if (todo.empty()) {
        std::printf("sweep %s: all %zu runs are done\n", spec.name.c_str(), spec.runs.size());
      } else {
        fs::create_directories(dir / "slurm");
        const fs::path script = dir / "slurm" / "sweep.sbatch";
        metarl::write_file_atomic(script, metarl::slurm_script(spec, dir, self, todo));
        spdlog::info("submitting {} ({} array tasks)", script.string(), todo.size());
        const std::string job = metarl::submit_slurm(script, sweep_wait);
        std::printf("submitted job %s: %zu runs of sweep %s in %s\n", job.c_str(), todo.size(), spec.name.c_str(),
                    dir.string().c_str());
        if (sweep_wait) {
          size_t done = 0;
          for (const auto& r : spec.runs) done += metarl::run_status(spec, dir, r) == metarl::RunStatus::Done;
          std::printf("job %s finished: %zu of %zu runs done\n", job.c_str(), done, spec.runs.size());
          if (done != spec.runs.size()) return 1;
        }
      }
    } else {
      if (sweep_dry_run || sweep_wait) throw metarl::Error("sweep: --dry-run and --wait are for --backend slurm");
      // One pool per sweep directory (each worker also locks its run's directory).
      const metarl::RunLock lock(dir, "sweep --jobs " + std::to_string(sweep_jobs));
      metarl::prepare_sweep_dir(spec, dir);
      const metarl::PoolResult r = metarl::run_local(spec, dir, sweep_jobs, self);
      std::printf("sweep %s: %d finished, %d already done, %d failed, %d stopped, %d not started; %s\n",
                  spec.name.c_str(), r.finished, r.skipped, r.failed, r.interrupted, r.not_started,
                  dir.string().c_str());
      return metarl::pool_exit_status(r);
    }
    return 0;
  }

 private:
  CLI::App* cmd_ = nullptr;
  // The archive's runs copied into the sweep directory (under its lock) before anything runs.
  void restore(const metarl::SweepSpec& unbound, const fs::path& dir) const {
    if (sweep_dry_run) throw metarl::Error("sweep: --restore writes the sweep directory; --dry-run writes nothing");
    metarl::SweepSpec spec = unbound;
    metarl::bind_sweep_dir(spec, dir);
    const metarl::RunLock lock(dir, "sweep --restore");
    metarl::prepare_sweep_dir(spec, dir);
    metarl::restore_runs(unbound, dir, sweep_restore);
  }

  std::string sweep_spec, sweep_backend = "local", sweep_out, sweep_restore;
  int sweep_jobs = 1;
  bool sweep_dry_run = false, sweep_wait = false, sweep_status = false;
};

// `metarl sweep-run`: one run of a sweep (the workers' and array tasks' command).
class SweepRunCommand {
 public:
  explicit SweepRunCommand(CLI::App& app) {
    cmd_ = app.add_subcommand("sweep-run", "One run of a sweep (what the sweep's workers and array tasks run)");
    cmd_->add_option("--sweep", sweep_run_dir, "Sweep directory")->required();
    cmd_->add_option("--index", sweep_run_index, "Index of the run in the sweep's sweep.json")->required();
  }
  bool chosen() const { return cmd_->parsed(); }
  int run() const { return metarl::sweep_run(sweep_run_dir, sweep_run_index); }

 private:
  CLI::App* cmd_ = nullptr;
  std::string sweep_run_dir;
  int sweep_run_index = -1;
};

// `metarl report`: one or more sweeps aggregated over seeds.
class ReportCommand {
 public:
  explicit ReportCommand(CLI::App& app) {
    cmd_ = app.add_subcommand(
        "report", "Aggregate a sweep over seeds: return and SMS tables (Markdown, LaTeX), learning curves (SVG)");
    cmd_->add_option("--sweep", report_sweeps, "Sweep directory (repeatable: several sweeps in one report)")
        ->required();
    cmd_->add_option("--out", report_out, "Where the tables and figures go (default SWEEP/report for one sweep)");
    cmd_->add_flag("--archive-runs", report_archive,
                   "Also keep each evaluated run's results (JSON and CSV, no checkpoints) in OUT/runs/: OUT is "
                   "then a sweep directory to report from again, and `metarl sweep --restore OUT` resumes the "
                   "sweep elsewhere without training them again (one --sweep only)");
    cmd_->add_flag("--keep-checkpoints", report_checkpoints,
                   "With --archive-runs: also keep each run's checkpoints/untrained.pt and final.pt, so that the "
                   "archive's runs can be evaluated and analysed on any machine");
  }
  bool chosen() const { return cmd_->parsed(); }
  int run() const {
    if (report_out.empty() && report_sweeps.size() > 1)
      throw metarl::Error("report: give --out DIR for a report over several sweeps");
    const fs::path out = report_out.empty() ? fs::path(report_sweeps[0]) / "report" : fs::path(report_out);
    if (report_archive && report_sweeps.size() > 1)
      throw metarl::Error("report: --archive-runs keeps the runs of one sweep; give one --sweep");
    if (report_checkpoints && !report_archive)
      throw metarl::Error("report: --keep-checkpoints keeps checkpoints in the run archive; give --archive-runs too");
    const metarl::SweepReport r =
        metarl::write_sweep_report(std::vector<fs::path>(report_sweeps.begin(), report_sweeps.end()), out);
    std::cout << r.markdown;
    if (report_archive)
      spdlog::info("kept the results{} of {} run(s) in {}", report_checkpoints ? " and checkpoints" : "",
                   metarl::write_run_archive(report_sweeps[0], out, report_checkpoints), (out / "runs").string());
    spdlog::info("wrote {} (report.md, report.json{}, {} figures)", out.string(),
                 r.latex.empty() ? "" : ", sms_tables.tex", r.figures.size());
    return 0;
  }

 private:
  CLI::App* cmd_ = nullptr;
  std::vector<std::string> report_sweeps;
  std::string report_out;
  bool report_archive = false;
  bool report_checkpoints = false;
};

// `metarl plot`: learning curves of runs, without a sweep.
class PlotCommand {
 public:
  explicit PlotCommand(CLI::App& app) {
    cmd_ = app.add_subcommand("plot", "Learning curves of one or more runs (SVG, and PNG where rsvg-convert is)");
    cmd_->add_option("--run", runs, "Run directory (several: one curve each, on shared charts)")->required();
    cmd_->add_option("--out", out, "Where the charts go (default: the first run's plots/)");
  }
  bool chosen() const { return cmd_->parsed(); }
  int run() const {
    const fs::path dir = out.empty() ? fs::path(runs[0]) / "plots" : fs::path(out);
    for (const fs::path& f : metarl::plot_runs(std::vector<fs::path>(runs.begin(), runs.end()), dir))
      std::cout << "wrote " << f.string() << "\n";
    return 0;
  }

 private:
  CLI::App* cmd_ = nullptr;
  std::vector<std::string> runs;
  std::string out;
};

// `metarl config`: the config schema.
class ConfigCommand {
 public:
  explicit ConfigCommand(CLI::App& app) {
    cmd_ = app.add_subcommand("config", "Print the config schema: defaults as JSON, or the key table");
    cmd_->add_flag("--markdown", markdown, "Print the Markdown table of every key (docs/config.md)");
  }
  bool chosen() const { return cmd_->parsed(); }
  int run() const {
    if (markdown)
      std::cout << metarl::run_config_schema().markdown();
    else
      std::cout << metarl::run_config_schema().defaults().dump(2) << "\n";
    return 0;
  }

 private:
  CLI::App* cmd_ = nullptr;
  bool markdown = false;
};

}  // namespace

int main(int argc, char** argv) {
  spdlog::set_default_logger(spdlog::stderr_logger_mt("metarl"));
  spdlog::set_pattern("[%H:%M:%S] %v");

  CLI::App app{"metarl: meta-reinforcement learning under partial observability"};
  app.set_version_flag("--version", metarl::build_identity());
  app.require_subcommand(0, 1);
  TrainCommand train(app);         // parsing writes into its members
  EvalCommand eval(app);           // parsing writes into its members
  AnalyseCommand analyse(app);     // parsing writes into its members
  BayesCommand bayes(app);         // parsing writes into its members
  TasksCommand tasks(app);         // parsing writes into its members
  SweepCommand sweep(app);         // parsing writes into its members
  SweepRunCommand sweep_run(app);  // parsing writes into its members
  ReportCommand report(app);       // parsing writes into its members
  PlotCommand plot(app);           // parsing writes into its members
  ConfigCommand config(app);       // parsing writes into its members

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? 0 : 2;
  }
  if (app.get_subcommands().empty()) {
    std::fprintf(
        stderr,
        "%s\nerror: a subcommand is required (train, eval, analyse, bayes, sweep, report, plot, tasks, config)\n",
        app.help().c_str());
    return 2;
  }
  try {
    if (train.chosen()) return train.run();
    if (eval.chosen()) return eval.run();
    if (analyse.chosen()) return analyse.run();
    if (bayes.chosen()) return bayes.run();
    if (tasks.chosen()) return tasks.run();
    if (sweep.chosen()) return sweep.run();
    if (sweep_run.chosen()) return sweep_run.run();
    if (report.chosen()) return report.run();
    if (plot.chosen()) return plot.run();
    if (config.chosen()) return config.run();
  } catch (const metarl::Error& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 2;
  } catch (const fs::filesystem_error& e) {
    // A path that cannot be made or written (under a file, in /proc, no permission): the
    // user's to change. Its message names the operation and the path.
    std::fprintf(stderr, "error: %s\n", e.what());
    return 2;
  } catch (const std::bad_alloc&) {
    std::fprintf(stderr,
                 "error: out of memory: the sizes asked for (episodes, environments, analysis or evaluation "
                 "sizes) cannot be allocated on this machine; ask for fewer\n");
    return 2;
  } catch (const std::length_error& e) {
    std::fprintf(stderr, "error: a size asked for is past what can be allocated (%s); ask for fewer\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "internal error: %s\n", e.what());
    return 1;
  }
  return 0;
}
