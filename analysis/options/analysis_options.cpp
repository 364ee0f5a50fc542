#include "analysis/options/analysis_options.h"

#include <sstream>

#include "core/error.h"

namespace metarl {

std::vector<ConfigField> analysis_fields() {
  return {
      integer_field(
          "analysis.train_episodes", 300, 2, 1.0e7,
          "`metarl analyse`: Bayes-optimal reference episodes the mapping functions are fitted on (method §4.1; "
          "authors: 300-1000)."),
      integer_field("analysis.test_episodes", 200, 1, 1.0e7,
                    "`metarl analyse`: reference episodes, on other tasks, the dissimilarities are measured on."),
      string_field("analysis.mapper_hidden", "64,128,64",
                   "`metarl analyse`: hidden ReLU layer widths of each mapping MLP, comma-separated (method §4.3)."),
      number_field("analysis.lr", 1e-3, 0, 1, "`metarl analyse`: Adam learning rate of the mapping MLPs.", true),
      integer_field("analysis.batch_size", 64, 1, 1000000, "`metarl analyse`: minibatch size of the mapping MLPs."),
      integer_field("analysis.max_epochs", 500, 1, 1000000, "`metarl analyse`: epoch limit of each mapping MLP."),
      integer_field("analysis.patience", 10, 1, 1000000,
                    "`metarl analyse`: epochs without a better validation loss before a mapping MLP stops early."),
      number_field("analysis.validation_fraction", 0.2, 0, 0.9,
                   "`metarl analyse`: fraction of the training episodes held out for early stopping.", true),
      integer_field("analysis.seed", -1, -1, 9.0e15,
                    "`metarl analyse`: seed of the reference tasks and the mapping MLPs; -1 uses the run's seed."),
      integer_field("analysis.workers", 2, 1, 256,
                    "`metarl analyse`: mapping MLPs fitted at once, a thread each (results do not depend on it)."),
      choice_field(
          "analysis.bayes_state", "belief", {"belief", "belief_and_steps_to_go"},
          "`metarl analyse`: the Bayes machine's state that is mapped: the belief alone (method §2, the authors' "
          "analysis; the Bayes policy still reads the steps-to-go from the reference), or the belief with the "
          "steps-to-go as a fraction of the horizon (the default before 2026-12-24: on the oracle it made every "
          "layer's D_s(B->M) ~0)."),
      integer_field("analysis.picture_points", 3000, 1, 1000000,
                    "`metarl analyse`: points drawn per state-space picture (test steps, evenly subsampled)."),
  };
}

namespace {

// "64,128,64" -> {64, 128, 64}; anything else names the key.
std::vector<int> layer_widths(const std::string& widths, const std::string& source) {
  std::vector<int> out;
  std::stringstream ss(widths);
  std::string item;
  while (std::getline(ss, item, ',')) {
    size_t used = 0;
    int w = 0;
    try {
      w = std::stoi(item, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used == 0 || used != item.size() || w < 1 || w > 65536)
      throw Error(source + ": key 'analysis.mapper_hidden': \"" + widths +
                  "\" is not a comma-separated list of layer widths in [1, 65536] (e.g. \"64,128,64\")");
    out.push_back(w);
  }
  if (out.empty()) throw Error(source + ": key 'analysis.mapper_hidden': empty; expected widths like \"64,128,64\"");
  return out;
}

}  // namespace

AnalysisOptions AnalysisOptions::from(const json& resolved, const std::string& source) {
  const json& a = resolved.at("analysis");
  AnalysisOptions o;
  o.train_episodes = a.at("train_episodes").get<int>();
  o.test_episodes = a.at("test_episodes").get<int>();
  o.picture_points = a.at("picture_points").get<int>();
  o.workers = a.at("workers").get<int>();
  o.bayes_steps_to_go = a.at("bayes_state").get<std::string>() == "belief_and_steps_to_go";
  o.seed = a.at("seed").get<int64_t>();
  o.mapper_hidden = layer_widths(a.at("mapper_hidden").get<std::string>(), source);
  o.lr = a.at("lr").get<double>();
  o.batch_size = a.at("batch_size").get<int>();
  o.max_epochs = a.at("max_epochs").get<int>();
  o.patience = a.at("patience").get<int>();
  o.validation_fraction = a.at("validation_fraction").get<double>();
  return o;
}

}  // namespace metarl
