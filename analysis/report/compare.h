#pragma once
// An agent's evaluation set against the two references of method.md conventions and §1.8: the
// reference Bayes-optimal solver and the uniform random policy, on the same task.
#include <nlohmann/json.hpp>
#include <optional>
#include <string>

#include "envs/common/evaluate.h"

namespace metarl {

struct References {
  // False for a task without a Bayes-optimal solver: only the random policy was played, and
  // every Bayes field of the comparison is null (with `bayes_skipped` saying why).
  bool has_bayes = true;
  std::string solver;                           // name of the reference (finite-horizon) solver
  double bayes_value = 0;                       // its discounted value at the initial belief
  std::optional<double> bayes_expected_return;  // its exact undiscounted return, where known
  EvalStats bayes;                              // Monte Carlo of its policy
  EvalStats random;                             // Monte Carlo of the uniform random policy
  double solve_seconds = 0;
};

// Solves the reference solver and plays it and the random policy for `episodes` episodes
// on the evaluation stream of `seed` (the random policy alone when the task has no solver).
// overall/offset: as evaluate's (the random agent's episodes from offset, the Bayes agent's after).
References compute_references(const Task& task, int64_t episodes, uint64_t seed, int num_envs = 1000,
                              Progress* overall = nullptr, double offset = 0);

// Normalized score (R - R_random) / (R_bayes - R_random) on episode returns.
double normalized_score(double agent_return, double bayes_return, double random_return);

// The gap mean(bayes) - mean(agent) with its standard error: paired episode by episode when
// both were played on the same stream (same episode count; see EvalStats::returns), else
// from the two standard errors.
struct Gap {
  double mean = 0, sem = 0;
  bool paired = false;
};
Gap gap_to(const EvalStats& bayes, const EvalStats& agent);

// The fields of eval.json that compare `sampled` (and `greedy`, if given) with the references.
// With an exact Bayes return, `return_cv_mean` = that return minus the paired gap: the Bayes
// agent's Monte Carlo error on the shared episodes cancels (a control variate), so its
// standard error is the gap's, not the return's.
nlohmann::json compare_with_references(const EvalStats& sampled, const EvalStats* greedy, const References& refs,
                                       std::optional<double> solved_threshold);

}  // namespace metarl
