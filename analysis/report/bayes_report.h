#pragma once
// `metarl bayes`: every solver of a task, its value at the initial belief, a Monte Carlo
// estimate of its policy's returns, its solve time; and the random policy's returns.
#include <nlohmann/json.hpp>

#include "envs/common/env.h"

namespace metarl {

// The object printed by `metarl bayes --json`: {"task", "solvers": [{"name", "value",
// "mc_discounted_mean", "mc_discounted_sem", "mc_return_mean", "mc_return_sem", "seconds",
// ...solver info}], "random_discounted_mean", "random_return_mean", "episodes"}.
nlohmann::json bayes_report(const Task& task, int64_t episodes, uint64_t seed);
std::string format_bayes_report(const nlohmann::json& report);

}  // namespace metarl
