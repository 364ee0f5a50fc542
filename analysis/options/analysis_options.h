#pragma once
// The keys of `metarl analyse` (analysis.*, the state machine simulation of method §4) and the
// typed options they resolve to. Declared in this layer, below agents/ where the run config's
// schema is assembled, so that the schema can take them; sms/ (above agents/) reads them.
#include <vector>

#include "core/config.h"

namespace metarl {

// The defaults are the schema's (analysis_fields), applied when a config is resolved.
struct AnalysisOptions {
  int train_episodes = 0, test_episodes = 0, picture_points = 0, workers = 1;
  int64_t seed = -1;               // analysis.seed; -1: the run's seed
  bool bayes_steps_to_go = false;  // analysis.bayes_state "belief_and_steps_to_go"
  std::vector<int> mapper_hidden;  // analysis.mapper_hidden, parsed
  double lr = 0;
  int batch_size = 0, max_epochs = 0, patience = 0;
  double validation_fraction = 0;
  // From a resolved run config (its "analysis" section); `source` names it in errors.
  static AnalysisOptions from(const json& resolved, const std::string& source);
};

std::vector<ConfigField> analysis_fields();

}  // namespace metarl
