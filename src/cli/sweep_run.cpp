#include "sweep_run.h"

#include <spdlog/spdlog.h>

#include "metarl/core/error.h"
#include "metarl/core/system.h"
#include "sms/analyse.h"
#include "sweep/sweep.h"
#include "trainer/evaluation.h"
#include "trainer/run_config.h"
#include "trainer/threads.h"
#include "trainer/trainer.h"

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

  if (!fs::exists(dir / "checkpoints" / "final.pt")) {
    TrainOptions options;
    options.stop = &stop_requested();
    if (fs::exists(dir / "config.json") && !holds_a_checkpoint(dir)) {
      // Stopped before its first checkpoint: nothing in it is worth keeping.
      spdlog::info("{} holds no checkpoint yet: starting it again", dir.string());
      fs::remove_all(dir);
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
    EvalRequest req;
    req.run_dir = dir;
    req.task = task;
    if (spec.eval_episodes > 0) req.episodes = spec.eval_episodes;
    fs::path written;
    const json r = run_evaluation(req, &written);
    spdlog::info("evaluated {} on {}: return {:.3f}, normalized {:.4f}; wrote {}", run.name,
                 r["task"].get<std::string>(), r["return_mean"].get<double>(), r["normalized_score"].get<double>(),
                 written.string());
  }
  if (spec.analyse && !fs::exists(dir / "analysis" / "sms.json")) {
    if (stop_requested().load()) return 128 + received_stop_signal();
    AnalyseRequest req;
    req.run_dir = dir;
    run_analysis(req);
    spdlog::info("analysed {}: wrote {}", run.name, (dir / "analysis" / "sms.json").string());
  }
  return 0;
}

}  // namespace metarl
