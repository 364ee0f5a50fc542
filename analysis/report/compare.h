#pragma once
// An agent's evaluation set against the two references of SPEC conventions and §1.8: the
// reference Bayes-optimal solver and the uniform random policy, on the same task.
#include <nlohmann/json.hpp>
#include <optional>
#include <string>

#include "metarl/evaluate.h"

namespace metarl {

struct References {
  std::string solver;      // name of the reference (finite-horizon) solver
  double bayes_value = 0;  // its discounted value at the initial belief
  EvalStats bayes;         // Monte Carlo of its policy
  EvalStats random;        // Monte Carlo of the uniform random policy
  double solve_seconds = 0;
};

// Solves the reference solver and plays it and the random policy for `episodes` episodes
// on the evaluation stream of `seed`.
References compute_references(const Task& task, int64_t episodes, uint64_t seed, int num_envs = 1000);

// Normalized score (R - R_random) / (R_bayes - R_random) on episode returns.
double normalized_score(double agent_return, double bayes_return, double random_return);

// The fields of eval.json that compare `sampled` (and `greedy`, if given) with the references.
nlohmann::json compare_with_references(const EvalStats& sampled, const EvalStats* greedy, const References& refs,
                                       std::optional<double> solved_threshold);

}  // namespace metarl
