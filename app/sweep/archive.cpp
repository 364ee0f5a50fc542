#include "app/sweep/archive.h"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <map>
#include <vector>

#include "core/error.h"
#include "core/files.h"

namespace metarl {
namespace fs = std::filesystem;

namespace {
constexpr const char* kManifest = "archive.json";

// A run's results: its JSON and CSV files and those of its analysis/ (not its checkpoints,
// logs, figures, failure or restore record; the lock's file and temporaries have other
// endings), as paths relative to the run directory, eval.json last: it is what marks a run
// as kept, so a copy cut short is not one.
std::vector<fs::path> result_files(const fs::path& run_dir) {
  std::vector<fs::path> files;
  for (const fs::path& sub : {fs::path(), fs::path("analysis")}) {
    if (!fs::is_directory(run_dir / sub)) continue;
    for (const auto& e : fs::directory_iterator(run_dir / sub)) {
      const std::string name = e.path().filename().string(), ext = e.path().extension().string();
      if (!e.is_regular_file() || (ext != ".json" && ext != ".csv")) continue;
      if (name == kFailedFile || name == kRestoredFile) continue;
      files.push_back(sub / name);
    }
  }
  std::stable_partition(files.begin(), files.end(), [](const fs::path& f) { return f != "eval.json"; });
  return files;
}

// The two checkpoints an archive may keep: the analysis compares the trained model with the untrained one.
const fs::path kKeptCheckpoints[] = {"checkpoints/untrained.pt", "checkpoints/final.pt"};

// The results, and the kept checkpoints where `checkpoints` and the run has them (before
// eval.json, which marks the copy as whole).
void copy_results(const fs::path& from, const fs::path& to, bool checkpoints) {
  std::vector<fs::path> files = result_files(from);
  if (checkpoints)
    for (const fs::path& c : kKeptCheckpoints)
      if (fs::exists(from / c)) files.insert(files.begin(), c);
  for (const fs::path& f : files) write_file_atomic(to / f, read_file(from / f, "run result"));
}

bool same_directory(const fs::path& a, const fs::path& b) {
  std::error_code ec;
  return fs::exists(a) && fs::exists(b) && fs::equivalent(a, b, ec);
}

// The sweep directory whose configs the runs in `dir` were bound to: its own, or for an
// archive, the one its manifest records.
fs::path bound_directory(const fs::path& dir) {
  if (!fs::exists(dir / kManifest)) return fs::absolute(dir).lexically_normal();
  const json m = load_json_file((dir / kManifest).string());
  if (!m.contains("sweep_dir") || !m["sweep_dir"].is_string())
    throw Error((dir / kManifest).string() + ": sweep_dir: expected the archived sweep's directory (a string)");
  return fs::path(m["sweep_dir"].get<std::string>());
}
}  // namespace

int write_run_archive(const fs::path& sweep_dir, const fs::path& archive_dir, bool keep_checkpoints) {
  const SweepSpec spec = load_sweep_dir(sweep_dir);
  int kept = 0;
  const bool in_place = same_directory(sweep_dir, archive_dir);  // a report made from the archive itself
  for (const SweepRun& run : spec.runs) {
    const fs::path dir = run_dir_of(sweep_dir, run);
    if (!fs::exists(dir / "eval.json") || fs::exists(dir / kFailedFile)) continue;
    if (!in_place) copy_results(dir, run_dir_of(archive_dir, run), keep_checkpoints);
    ++kept;
  }
  if (!in_place) {
    write_file_atomic(archive_dir / "sweep.json", read_file(sweep_dir / "sweep.json", "sweep file"));
    const json manifest = {{"sweep_dir", bound_directory(sweep_dir).string()}};
    write_file_atomic(archive_dir / kManifest, manifest.dump(2) + "\n");
  }
  return kept;
}

int restore_runs(const SweepSpec& spec, const fs::path& sweep_dir, const fs::path& archive_dir) {
  if (!fs::exists(archive_dir / kManifest))
    throw Error("sweep --restore " + archive_dir.string() + ": no " + kManifest +
                " (not an archive written by `metarl report --archive-runs`)");
  std::map<std::string, json> archived;
  for (const SweepRun& run : load_sweep_dir(archive_dir).runs) archived[run.name] = run.config;
  SweepSpec at_archive = spec, here = spec;
  bind_sweep_dir(at_archive, bound_directory(archive_dir));
  bind_sweep_dir(here, sweep_dir);
  int restored = 0;
  for (size_t i = 0; i < spec.runs.size(); ++i) {
    const SweepRun& run = here.runs[i];
    const fs::path from = run_dir_of(archive_dir, run), to = run_dir_of(sweep_dir, run);
    if (!archived.count(run.name) || !holds_all_results(here, from)) continue;
    if (run_status(here, sweep_dir, run) == RunStatus::Done) continue;
    if (with_current_key_names(archived[run.name], archive_dir.string()) !=
        with_current_key_names(at_archive.runs[i].config, spec.spec_path.string()))
      throw Error("sweep --restore " + archive_dir.string() + ": run " + run.name +
                  " was trained with another config than " + spec.spec_path.string() + " gives it");
    if (fs::exists(to / "config.json"))
      throw Error("sweep --restore: " + to.string() + " holds a training of its own; remove it to restore " +
                  from.string() + " in its place");
    copy_results(from, to, true);
    write_file_atomic(to / kRestoredFile,
                      json({{"from", fs::absolute(archive_dir).lexically_normal().string()}}).dump(2) + "\n");
    ++restored;
  }
  spdlog::info("restored {} finished run(s) from {}", restored, archive_dir.string());
  return restored;
}

}  // namespace metarl
