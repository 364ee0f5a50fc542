#pragma once
// `metarl report --sweep DIR`: a sweep's runs aggregated over seeds into the paper's tables
// (returns against the Bayes-optimal and random agents; SMS dissimilarities in the layout of
// SPEC §4.6 with Welch's t-test) and figures (learning curves, the pooled SMS view).
#include <filesystem>
#include <string>

#include "metarl/core/config.h"

namespace metarl {

struct SweepReport {
  json summary;          // report.json: every aggregate the tables show
  std::string markdown;  // report.md
  std::string latex;     // sms_tables.tex
  std::vector<std::filesystem::path> figures;
};

// Reads the sweep's runs (runs without eval.json are listed as missing) and writes
// report.json, report.md, sms_tables.tex and the SVG figures into `out_dir`.
SweepReport write_sweep_report(const std::filesystem::path& sweep_dir, const std::filesystem::path& out_dir);

}  // namespace metarl
