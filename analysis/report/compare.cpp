#include "analysis/report/compare.h"

#include <chrono>
#include <cmath>

namespace metarl {

References compute_references(const Task& task, int64_t episodes, uint64_t seed, int num_envs, Progress* overall,
                              double offset) {
  References refs;
  RandomPolicy random(seed);
  refs.random = evaluate(random, task, episodes, num_envs, seed, "eval", false, overall, offset);
  auto solvers = task.make_solvers();
  if (solvers.empty()) {
    refs.has_bayes = false;
    return refs;
  }
  std::shared_ptr<BayesSolver> reference = std::move(solvers.front());
  const auto start = std::chrono::steady_clock::now();
  solve_within_limits(*reference, task.spec().id);
  refs.solve_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  refs.solver = reference->name();
  refs.bayes_value = reference->initial_value();
  refs.bayes_expected_return = reference->expected_episode_return();
  BayesPolicy bayes(reference);
  refs.bayes =
      evaluate(bayes, task, episodes, num_envs, seed, "eval", true, overall, offset + static_cast<double>(episodes));
  return refs;
}

double normalized_score(double agent_return, double bayes_return, double random_return) {
  return (agent_return - random_return) / (bayes_return - random_return);
}

Gap gap_to(const EvalStats& bayes, const EvalStats& agent) {
  Gap g;
  g.mean = bayes.episode_return.mean() - agent.episode_return.mean();
  const size_t n = agent.returns.size();
  if (n > 1 && n == bayes.returns.size() && static_cast<int64_t>(n) == agent.episode_return.count()) {
    RunningStats d;
    for (size_t k = 0; k < n; ++k) d.add(bayes.returns[k] - agent.returns[k]);
    g.sem = d.sem();
    g.paired = true;
  } else {
    g.sem = std::hypot(agent.episode_return.sem(), bayes.episode_return.sem());
  }
  return g;
}

nlohmann::json compare_with_references(const EvalStats& sampled, const EvalStats* greedy, const References& refs,
                                       std::optional<double> solved_threshold) {
  const double r = sampled.episode_return.mean();
  const double rb = refs.bayes.episode_return.mean();
  const double rr = refs.random.episode_return.mean();
  const Gap gap = gap_to(refs.bayes, sampled);
  nlohmann::json out = {
      {"episodes", sampled.episode_return.count()},
      {"return_mean", r},
      {"return_sem", sampled.episode_return.sem()},
      {"discounted_return_mean", sampled.discounted_return.mean()},
      {"discounted_return_sem", sampled.discounted_return.sem()},
      {"episode_length_mean", sampled.episode_length.mean()},
      {"bayes_solver", refs.solver},
      {"bayes_return", rb},
      {"bayes_return_sem", refs.bayes.episode_return.sem()},
      {"bayes_value", refs.bayes_value},
      {"bayes_discounted_return_mean", refs.bayes.discounted_return.mean()},
      {"random_return", rr},
      {"random_return_sem", refs.random.episode_return.sem()},
      {"normalized_score", normalized_score(r, rb, rr)},
      {"normalized_score_sem", sampled.episode_return.sem() / std::abs(rb - rr)},
      {"gap_to_bayes", gap.mean},
      {"gap_to_bayes_sem", gap.sem},
      {"gap_to_bayes_ci95", {gap.mean - 1.96 * gap.sem, gap.mean + 1.96 * gap.sem}},
      {"gap_to_bayes_paired", gap.paired},
      {"bayes_expected_return", refs.bayes_expected_return ? nlohmann::json(*refs.bayes_expected_return) : nullptr},
  };
  if (refs.bayes_expected_return && gap.paired) {
    out["return_cv_mean"] = *refs.bayes_expected_return - gap.mean;
    out["return_cv_sem"] = gap.sem;
  }
  if (greedy) {
    const Gap greedy_gap = gap_to(refs.bayes, *greedy);
    out["greedy_return_mean"] = greedy->episode_return.mean();
    out["greedy_return_sem"] = greedy->episode_return.sem();
    out["greedy_discounted_return_mean"] = greedy->discounted_return.mean();
    out["greedy_gap_to_bayes"] = greedy_gap.mean;
    out["greedy_gap_to_bayes_sem"] = greedy_gap.sem;
  }
  if (!refs.has_bayes) {
    for (const char* key :
         {"bayes_solver", "bayes_return", "bayes_return_sem", "bayes_value", "bayes_discounted_return_mean",
          "normalized_score", "normalized_score_sem", "gap_to_bayes", "gap_to_bayes_sem", "gap_to_bayes_ci95",
          "gap_to_bayes_paired", "greedy_gap_to_bayes", "greedy_gap_to_bayes_sem"})
      if (out.contains(key)) out[key] = nullptr;
    out["bayes_skipped"] = "the task has no Bayes-optimal solver";
  }
  if (solved_threshold) {
    out["solved_threshold"] = *solved_threshold;
    out["solved"] = r >= *solved_threshold;
  } else {
    out["solved_threshold"] = nullptr;
    out["solved"] = nullptr;
  }
  return out;
}

}  // namespace metarl
