#pragma once
// Sweeps (`metarl sweep`): a spec file of a base config and axes expands to named runs under
// one sweep directory; each run is trained, evaluated and (optionally) analysed by one
// `metarl sweep-run` process, started by a local pool or as one task of a Slurm job array.
// A run's status comes from the files in its directory, so running a sweep again skips
// finished runs and resumes interrupted ones.
#include <filesystem>
#include <string>
#include <utility>
#include <vector>

#include "core/config.h"

namespace metarl {

struct SweepRun {
  std::string name;
  json axes;         // axis name -> value of this run, in the spec's axis order
  std::string base;  // the base config file it came from
  json config;       // the user config: base file, then the spec's "set", then the axis values
};

struct SlurmSettings {
  std::string time = "04:00:00", mem = "4G", partition;
  int cpus_per_task = 1;
  int max_parallel = 0;            // array throttle (%N); 0: no limit
  std::vector<std::string> extra;  // more #SBATCH lines, e.g. "--qos=low"
};

struct SweepSpec {
  std::string name;
  std::filesystem::path spec_path;
  std::vector<std::string> axis_names;
  std::vector<SweepRun> runs;
  int64_t eval_episodes = 0;                                    // 0: each run's eval.episodes
  std::vector<std::pair<std::string, std::string>> eval_tasks;  // label -> task: more evaluations
  bool analyse = false;
  SlurmSettings slurm;
};

// Reads and expands a spec file. Errors name the file and the key path.
SweepSpec load_sweep_spec(const std::filesystem::path& spec_path);

// sweep.json in the sweep directory: the expanded runs (what `sweep-run` and `report` read).
json sweep_to_json(const SweepSpec& spec);
SweepSpec sweep_from_json(const json& j, const std::string& source);
// Replaces "{sweeps}" in every string of the runs' configs by the directory that holds
// sweep_dir (absolute): how one sweep names another's runs (oracle_transfer's pretrained
// weights) wherever the sweeps are written, not relative to the working directory.
void bind_sweep_dir(SweepSpec& spec, const std::filesystem::path& sweep_dir);
// Writes sweep.json, or checks that the one there describes the same runs.
// A run's config with former key names under the current ones: a sweep (or an archive)
// written before a key was renamed describes the same runs. Errors name `source`.
json with_current_key_names(const json& config, const std::string& source);
void prepare_sweep_dir(const SweepSpec& spec, const std::filesystem::path& sweep_dir);
SweepSpec load_sweep_dir(const std::filesystem::path& sweep_dir);

// One axis's part of a run name: the value for a placeholder axis ("bandit"), the key's last
// component and the value for a config-key axis ("seed3", "bottleneck16").
std::string run_name_part(const std::string& axis, const json& value);

std::filesystem::path run_dir_of(const std::filesystem::path& sweep_dir, const SweepRun& run);

enum class RunStatus { Pending, Partial, Trained, Done, Failed };
const char* status_name(RunStatus s);
// What a run's worker writes into its directory when the run fails (a diverged training, a
// refused checkpoint, a full disk): {"stage", "error", "exit_status", "time"}. Running the
// sweep again retries the run (and removes the file first).
constexpr const char* kFailedFile = "failed.json";
// Written into a run directory restored from an archive (sweep/archive.h): {"from": archive}.
// Such a run holds its results and no checkpoint: it counts as trained, and nothing can be
// evaluated or analysed in it again.
constexpr const char* kRestoredFile = "restored.json";
// Whether a run directory holds every result the sweep asks of a finished run: eval.json,
// each extra evaluation, and the analysis if the sweep analyses.
bool holds_all_results(const SweepSpec& spec, const std::filesystem::path& run_dir);
// From the files: Done when trained, evaluated (every evaluation) and analysed if asked;
// Failed when its last attempt failed and it is not done.
RunStatus run_status(const SweepSpec& spec, const std::filesystem::path& sweep_dir, const SweepRun& run);

// The local backend: `jobs` worker processes, each `<self> sweep-run --sweep DIR --index I`,
// its output appended to logs/<run>.log. SIGINT/SIGTERM stop it: the workers checkpoint and
// exit, and the sweep returns what became of its runs.
struct PoolResult {
  int finished = 0, skipped = 0, failed = 0, interrupted = 0;
  int not_started = 0;  // runs a stop kept from starting
  int stop_signal = 0;  // the signal that stopped the pool, 0 if none did
};
// The sweep's exit status: 128 + the stop signal whenever a stop left runs unfinished (in
// progress or never started: a script must not take such a sweep for complete), else 1 if a
// run failed, else 0.
int pool_exit_status(const PoolResult& r);
PoolResult run_local(const SweepSpec& spec, const std::filesystem::path& sweep_dir, int jobs,
                     const std::filesystem::path& metarl_binary);

// The Slurm backend: the job-array batch script for the runs not done (one array task per
// run, resources from the spec), and its submission with sbatch (`wait`: block until the
// array has finished). Returns sbatch's output (the job id).
std::string slurm_script(const SweepSpec& spec, const std::filesystem::path& sweep_dir,
                         const std::filesystem::path& metarl_binary, const std::vector<int>& indices);
std::string submit_slurm(const std::filesystem::path& script, bool wait);

}  // namespace metarl
