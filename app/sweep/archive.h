#pragma once
// A sweep's results kept beside its report, and a sweep resumed from them on another machine.
// Long sweeps outlive the machines they run on; their periodic checkpoints are too large to
// commit, but a finished run's results are small. The archive is itself a sweep directory
// (sweep.json, runs/<run>/ with each finished run's JSON and CSV files, analysis/*.json; with
// `keep_checkpoints` also checkpoints/untrained.pt and final.pt, what an analysis reads),
// so `metarl report` reads it as it reads the sweep, and `metarl sweep --restore` copies its
// runs into a new sweep directory, where they count as done and are not trained again.
#include <filesystem>

#include "app/sweep/sweep.h"

namespace metarl {

// Copies the results of every evaluated run of the sweep in `sweep_dir` (failed runs aside)
// into `archive_dir`, with the sweep's sweep.json and archive.json ({"sweep_dir": the absolute
// sweep directory the configs were bound to}); `keep_checkpoints` adds each run's
// untrained.pt and final.pt. Returns how many runs it holds.
int write_run_archive(const std::filesystem::path& sweep_dir, const std::filesystem::path& archive_dir,
                      bool keep_checkpoints = false);

// Copies into `sweep_dir` (prepared for `spec`) every run of the archive that holds all the
// results the spec asks for (its evaluations, its analysis if `analyse`) and is not done there
// yet (with the checkpoints the archive kept), marked with kRestoredFile. `spec` is as loaded from its file, before
// bind_sweep_dir: each archived run's config must equal the spec's bound to the archive's own
// sweep directory, else the restore is refused, naming the run. A run directory that already
// holds a training of its own is refused too (nothing is overwritten). Returns how many runs
// it restored.
int restore_runs(const SweepSpec& spec, const std::filesystem::path& sweep_dir,
                 const std::filesystem::path& archive_dir);

}  // namespace metarl
