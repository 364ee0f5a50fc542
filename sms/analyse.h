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

// The Bayes state an sms.json was computed with, as analysis.bayes_state names it: "belief" or
// "belief_and_steps_to_go". Read from its "bayes_state" field; files written before that field
// held the option's value describe the state in words ("…, then steps-to-go / horizon" or
// "… alone"), and files written before the option existed used the steps-to-go.
std::string sms_bayes_state(const nlohmann::json& sms);

// A few lines per checkpoint: the 8 numbers, as a table.
std::string format_sms_summary(const nlohmann::json& sms);

}  // namespace metarl
