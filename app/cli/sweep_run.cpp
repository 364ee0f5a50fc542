#include "app/cli/sweep_run.h"

#include <spdlog/spdlog.h>

#include "agents/trainer/evaluation.h"
#include "agents/trainer/run_config.h"
#include "agents/trainer/threads.h"
#include "agents/trainer/trainer.h"
#include "app/cli/build_identity.h"
#include "app/sweep/sweep.h"
#include "core/error.h"
#include "core/files.h"
#include "core/run_lock.h"
#include "core/system.h"
#include "sms/analyse.h"

namespace metarl {
namespace fs = std::filesystem;

namespace {
bool holds_a_checkpoint(const fs::path& run_dir) {
  const fs::path dir = run_dir / "checkpoints";
  if (!fs::is_directory(dir)) return false;
  for (const auto& e : fs::directory_iterator(dir))
    if (e.path().extension() == ".pt") return true;
  return false;
}

// Train (or resume), evaluate, analyse: whatever the run's files say is left. `stage` says
// which is under way, for the failure record.
int run_stages(const SweepSpec& spec, const fs::path& sweep_dir, int index, const fs::path& dir, std::string* stage) {
  const SweepRun& run = spec.runs[static_cast<size_t>(index)];
  const RunConfig cfg = RunConfig::from_json(run.config, (sweep_dir / "sweep.json").string() + ", run " + run.name);
  if (fs::exists(dir / kRestoredFile) && run_status(spec, sweep_dir, run) != RunStatus::Done)
    throw Error("run " + run.name +
                " was restored from an archive without its checkpoints, and its evaluation or "
                "analysis is missing: it cannot be made from results alone; remove " +
                dir.string() + " to train the run again");
  if (!fs::exists(dir / "checkpoints" / "final.pt")) {
    TrainOptions options;
    options.build = build_identity();
    options.stop = &stop_requested();
    if (fs::exists(dir / "config.json") && !holds_a_checkpoint(dir)) {
      // Stopped before its first checkpoint: nothing in it is worth keeping.
      spdlog::info("{} holds no checkpoint yet: starting it again", dir.string());
      for (const auto& e : fs::directory_iterator(dir))
        if (e.path().filename() != RunLock::kHolderFile) fs::remove_all(e.path());
    }
    options.resume = fs::exists(dir / "config.json");
    const TrainSummary summary = train(cfg, dir, options);
    if (summary.interrupted) {
      spdlog::info("stopped after update {}; running the sweep again resumes it", summary.updates);
      return 128 + received_stop_signal();
    }
  }
  std::vector<std::optional<std::string>> tasks = {std::nullopt};
  for (const auto& [label, task] : spec.eval_tasks) tasks.emplace_back(task);
  for (const auto& task : tasks) {
    if (fs::exists(dir / eval_file_name("final", task))) continue;
    if (stop_requested().load()) return 128 + received_stop_signal();
    *stage = task ? "eval on " + *task : "eval";
    EvalRequest req;
    req.run_dir = dir;
    req.task = task;
    fs::path written;
    const json r = run_evaluation(req, &written);
    const json& norm = r["normalized_score"];  // null without a Bayes reference
    spdlog::info("evaluated {} on {}: return {:.3f}, normalized {}; wrote {}", run.name, r["task"].get<std::string>(),
                 r["return_mean"].get<double>(), norm.is_number() ? fmt::format("{:.4f}", norm.get<double>()) : "-",
                 written.string());
  }
  if (spec.analyse && !fs::exists(dir / "analysis" / "sms.json")) {
    if (stop_requested().load()) return 128 + received_stop_signal();
    *stage = "analyse";
    AnalyseRequest req;
    req.run_dir = dir;
    const json r = run_analysis(req);
    if (r.contains("skipped"))
      spdlog::info("analysis of {} skipped: {}", run.name, r["skipped"].get<std::string>());
    else
      spdlog::info("analysed {}: wrote {}", run.name, (dir / "analysis" / "sms.json").string());
  }
  return 0;
}
}  // namespace

int sweep_run(const fs::path& sweep_dir, int index) {
  const SweepSpec spec = load_sweep_dir(sweep_dir);
  if (index < 0 || index >= static_cast<int>(spec.runs.size()))
    throw Error("sweep-run: --index " + std::to_string(index) + " is out of range: the sweep in " + sweep_dir.string() +
                " has runs 0.." + std::to_string(spec.runs.size() - 1));
  const SweepRun& run = spec.runs[static_cast<size_t>(index)];
  const fs::path dir = run_dir_of(sweep_dir, run);
  const RunConfig cfg = RunConfig::from_json(run.config, (sweep_dir / "sweep.json").string() + ", run " + run.name);
  configure_threads(cfg.threads);
  install_stop_handlers();
  spdlog::info("sweep {} run {} ({}): {}", spec.name, index, run.name, status_name(run_status(spec, sweep_dir, run)));

  const RunLock lock(dir, "sweep-run " + std::to_string(index) + " of " + sweep_dir.string());
  fs::remove(dir / kFailedFile);  // a retry
  std::string stage = "train";
  try {
    return run_stages(spec, sweep_dir, index, dir, &stage);
  } catch (const std::exception& e) {
    // Recorded in the run's directory, so `sweep --status` and `report` show the run as failed.
    const json failed = {
        {"stage", stage}, {"error", e.what()}, {"exit_status", dynamic_cast<const Error*>(&e) ? 2 : 1}};
    try {
      write_file_atomic(dir / kFailedFile, failed.dump(2) + "\n");
    } catch (const Error& write_error) {
      spdlog::error("could not record the failure in {}: {}", (dir / kFailedFile).string(), write_error.what());
    }
    throw;
  }
}

}  // namespace metarl
