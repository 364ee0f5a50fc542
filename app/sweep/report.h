#pragma once
// `metarl report --sweep DIR`: a sweep's runs aggregated over seeds into the paper's tables
// (returns against the Bayes-optimal and random agents; SMS dissimilarities in the layout of
// method §4.6 with Welch's t-test) and figures (learning curves, the pooled SMS view).
#include <filesystem>
#include <string>
#include <vector>

#include "core/config.h"

namespace metarl {

struct SweepReport {
  json summary;          // report.json: every aggregate the tables show
  std::string markdown;  // report.md
  std::string latex;     // sms_tables.tex
  std::vector<std::filesystem::path> figures;
};

// Reads the sweeps' runs (runs without eval.json are listed as missing) and writes
// report.json, report.md, sms_tables.tex and the SVG figures into `out_dir`. Runs are
// grouped by their non-seed axes and agent kind; with several sweeps the kind is labelled
// with its sweep ("predictive [oracle_transfer]"), so e.g. a transfer sweep and its
// from-scratch control share tables and learning-curve charts.
SweepReport write_sweep_report(const std::vector<std::filesystem::path>& sweep_dirs,
                               const std::filesystem::path& out_dir);

}  // namespace metarl
