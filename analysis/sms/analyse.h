#pragma once
// `metarl analyse`: state machine simulation of a trained run against the Bayes-optimal agent
// (method §4) for its checkpoints, both layers and both directions, and the state-space
// pictures (method §5.5). Writes analysis/sms.json and SVG files into the run directory.
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace metarl {

struct AnalyseRequest {
  std::filesystem::path run_dir;
  std::vector<std::string> checkpoints{"untrained", "final"};  // untrained | final | PATH
  std::vector<std::string> overrides;                          // "analysis.key=value"
};

constexpr int kSmsFormatVersion = 1;

// Returns the sms.json object as written. Checkpoints analysed earlier with the same
// settings and not analysed again are kept.
nlohmann::json run_analysis(const AnalyseRequest& request);

// A few lines per checkpoint: the 8 numbers, as a table.
std::string format_sms_summary(const nlohmann::json& sms);

}  // namespace metarl
