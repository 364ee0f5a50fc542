#pragma once
// `metarl plot`: the learning curves of one or more runs (their metrics.csv), one SVG per
// metric, and a PNG beside each where `rsvg-convert` (librsvg2-bin) is installed.
#include <filesystem>
#include <string>
#include <vector>

namespace metarl {

// A metrics.csv: its header and its complete numeric rows (a row cut short by a kill is
// left out).
struct MetricsTable {
  std::vector<std::string> columns;
  std::vector<std::vector<double>> rows;
  int index(const std::string& column) const;                 // -1 if absent
  std::vector<double> column(const std::string& name) const;  // empty if absent
};
MetricsTable read_metrics_csv(const std::filesystem::path& csv);

// Writes out_dir/<metric>.svg (and .png) for the episode return, discounted return, episode
// length and every losses/* column of the runs, against env steps, each run in one colour
// across the charts; when the runs share a task the return chart has its Bayes-optimal and
// random returns as reference lines (a run's eval.json's, else the task's solver's). Returns
// the files written.
std::vector<std::filesystem::path> plot_runs(const std::vector<std::filesystem::path>& run_dirs,
                                             const std::filesystem::path& out_dir);

// Converts an SVG file to PNG with rsvg-convert; false (and nothing written) if it is not
// installed. Throws if it is installed and fails.
bool svg_to_png(const std::filesystem::path& svg, const std::filesystem::path& png);

// Every picture metarl draws: `svg` written (atomically) and a PNG beside it (the same name,
// .png) where rsvg-convert is installed; if it is not, a warning says so once per process.
// Returns the files written.
std::vector<std::filesystem::path> write_picture_files(const std::filesystem::path& svg, const std::string& text);

}  // namespace metarl
