#pragma once
// `metarl sweep-run`: one run of a sweep, start to finish or from where it stopped.
#include <filesystem>

namespace metarl {

// Trains (or resumes) run `index` of the sweep in `sweep_dir`, then evaluates and analyses
// it as the sweep asks; each step is skipped if its output exists. Returns the process exit
// status: 0 done, 128 + signal when stopped by SIGTERM/SIGINT (checkpointed).
int sweep_run(const std::filesystem::path& sweep_dir, int index);

}  // namespace metarl
