// The `metarl` executable: parses arguments, calls one library function per subcommand,
// prints. User errors (metarl::Error, bad arguments) exit 2; internal errors exit 1.
#include <spdlog/sinks/stdout_sinks.h>
#include <spdlog/spdlog.h>

#include <CLI/CLI.hpp>
#include <cstdio>
#include <iostream>

#include "metarl/core/error.h"
#include "metarl/registry.h"
#include "report/bayes_report.h"
#include "sms/analyse.h"
#include "trainer/evaluation.h"
#include "trainer/run_config.h"
#include "trainer/threads.h"
#include "trainer/trainer.h"

namespace fs = std::filesystem;
using metarl::json;

namespace {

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
  std::printf("  Bayes-optimal (%s)  return %.3f ± %.3f, value %.4f\n", r["bayes_solver"].get<std::string>().c_str(),
              r["bayes_return"].get<double>(), r["bayes_return_sem"].get<double>(), r["bayes_value"].get<double>());
  std::printf("  random policy             %9.3f ± %.3f\n", r["random_return"].get<double>(),
              r["random_return_sem"].get<double>());
  std::printf("  normalized score          %9.4f ± %.4f\n", r["normalized_score"].get<double>(),
              r["normalized_score_sem"].get<double>());
  std::printf("  gap to Bayes              %9.3f  (95%% CI %.3f .. %.3f)\n", r["gap_to_bayes"].get<double>(),
              r["gap_to_bayes_ci95"][0].get<double>(), r["gap_to_bayes_ci95"][1].get<double>());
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

}  // namespace

int main(int argc, char** argv) {
  spdlog::set_default_logger(spdlog::stderr_logger_mt("metarl"));
  spdlog::set_pattern("[%H:%M:%S] %v");

  CLI::App app{"metarl: meta-reinforcement learning under partial observability"};
  app.require_subcommand(0, 1);

  auto* train = app.add_subcommand("train", "Train an agent from a JSON config into a run directory");
  std::string config_path, out_dir;
  std::vector<std::string> overrides;
  train->add_option("--config", config_path, "JSON config file")->required();
  train->add_option("--out", out_dir, "Run directory (default runs/<task>-<agent>-seed<seed>)");
  train->add_option("--set", overrides, "Override a config key: key.path=value (repeatable)");

  auto* eval =
      app.add_subcommand("eval", "Evaluate a run's checkpoint (or the bayes/random agent) against the references");
  std::string run_dir, checkpoint = "final", eval_task, agent;
  int64_t episodes = 0;
  uint64_t eval_seed = 1;
  bool eval_json = false;
  eval->add_option("--run", run_dir, "Run directory to evaluate");
  eval->add_option("--checkpoint", checkpoint, "untrained | final | PATH (default final)");
  eval->add_option("--task", eval_task, "Task to evaluate on (default: the run's task)");
  eval->add_option("--episodes", episodes, "Evaluation episodes (default: the run's eval.episodes, 50000)")
      ->check(CLI::PositiveNumber);
  eval->add_option("--agent", agent, "Evaluate a reference agent instead of a run: bayes | random")
      ->check(CLI::IsMember({"bayes", "random"}));
  eval->add_option("--seed", eval_seed, "Seed for a reference agent's evaluation (a run uses its own)");
  eval->add_flag("--json", eval_json, "Print the result as one JSON object");

  auto* analyse = app.add_subcommand(
      "analyse", "State machine simulation of a run against the Bayes-optimal agent, and state-space pictures");
  std::string analyse_run;
  std::vector<std::string> analyse_checkpoints, analyse_overrides;
  bool analyse_json = false;
  analyse->add_option("--run", analyse_run, "Run directory to analyse")->required();
  analyse->add_option("--checkpoint", analyse_checkpoints,
                      "untrained | final | PATH (repeatable; default: untrained and final)");
  analyse->add_option("--set", analyse_overrides, "Override an analysis setting: analysis.key=value (repeatable)");
  analyse->add_flag("--json", analyse_json, "Print analysis/sms.json instead of the summary");

  auto* bayes = app.add_subcommand("bayes", "Solve a task's Bayes-optimal agent and estimate its returns");
  std::string bayes_task;
  int64_t bayes_episodes = 20000;
  uint64_t bayes_seed = 1;
  bool bayes_json = false;
  bayes->add_option("--task", bayes_task, "Task id or task string, e.g. tiger_s08 or tiger(accuracy=0.7)")->required();
  bayes->add_option("--episodes", bayes_episodes, "Monte Carlo episodes per policy")->check(CLI::PositiveNumber);
  bayes->add_option("--seed", bayes_seed, "Seed of the evaluation stream");
  bayes->add_flag("--json", bayes_json, "Print the result as one JSON object");

  auto* tasks = app.add_subcommand("tasks", "List the registered task families, parameters and variant ids");
  bool variants_only = false;
  tasks->add_flag("--variants", variants_only, "Print only the variant ids, one per line");

  auto* config = app.add_subcommand("config", "Print the config schema: defaults as JSON, or the key table");
  bool markdown = false;
  config->add_flag("--markdown", markdown, "Print the Markdown table of every key (docs/config.md)");

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? 0 : 2;
  }

  if (app.get_subcommands().empty()) {
    std::fprintf(stderr, "%s\nerror: a subcommand is required (train, eval, analyse, bayes, tasks, config)\n",
                 app.help().c_str());
    return 2;
  }
  try {
    if (*train) {
      json user = metarl::load_json_file(config_path);
      for (const auto& o : overrides) metarl::run_config_schema().apply_override(user, o);
      const auto cfg = metarl::RunConfig::from_json(user, config_path);
      metarl::configure_threads(cfg.threads);
      const fs::path dir = out_dir.empty() ? default_run_dir(cfg) : out_dir;
      spdlog::info("run directory: {}", dir.string());
      const auto summary = metarl::train(cfg, dir);
      std::printf("trained %lld updates (%lld env steps) in %.1f s; last logged return %.3f\nrun: %s\n",
                  static_cast<long long>(summary.updates), static_cast<long long>(summary.env_steps),
                  summary.wall_seconds, summary.final_return, dir.string().c_str());
    } else if (*eval) {
      metarl::EvalRequest req;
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
              metarl::RunConfig::from_json(metarl::load_json_file(cfg_path.string()), cfg_path.string()).threads);
      }
      fs::path written;
      const json r = metarl::run_evaluation(req, &written);
      if (eval_json)
        std::cout << r.dump(2) << "\n";
      else
        print_eval(r);
      if (!written.empty()) spdlog::info("wrote {}", written.string());
    } else if (*analyse) {
      const fs::path cfg_path = fs::path(analyse_run) / "config.json";
      if (fs::exists(cfg_path))
        metarl::configure_threads(
            metarl::RunConfig::from_json(metarl::load_json_file(cfg_path.string()), cfg_path.string()).threads);
      metarl::AnalyseRequest req;
      req.run_dir = analyse_run;
      if (!analyse_checkpoints.empty()) req.checkpoints = analyse_checkpoints;
      req.overrides = analyse_overrides;
      const json r = metarl::run_analysis(req);
      if (analyse_json)
        std::cout << r.dump(2) << "\n";
      else
        std::cout << metarl::format_sms_summary(r);
      spdlog::info("wrote {}", (fs::path(analyse_run) / "analysis" / "sms.json").string());
    } else if (*bayes) {
      const auto task = metarl::make_task(bayes_task);
      const json r = metarl::bayes_report(*task, bayes_episodes, bayes_seed);
      if (bayes_json)
        std::cout << r.dump(2) << "\n";
      else
        std::cout << metarl::format_bayes_report(r);
    } else if (*tasks && variants_only) {
      for (const auto& v : metarl::task_variants()) std::printf("%s\n", v.id.c_str());
    } else if (*tasks) {
      for (const auto& f : metarl::task_families()) {
        std::printf("%s: %s\n", f.name.c_str(), f.help.c_str());
        for (const auto& p : f.params)
          std::printf("  %-10s default %-6s %s\n", p.name.c_str(), p.default_value.dump().c_str(), p.help.c_str());
      }
      std::printf("variants:\n");
      for (const auto& v : metarl::task_variants()) std::printf("  %-12s = %s\n", v.id.c_str(), v.task_string.c_str());
    } else if (*config) {
      if (markdown)
        std::cout << metarl::run_config_schema().markdown();
      else
        std::cout << metarl::run_config_schema().defaults().dump(2) << "\n";
    }
  } catch (const metarl::Error& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "internal error: %s\n", e.what());
    return 1;
  }
  return 0;
}
