#include "analysis/report/bayes_report.h"

#include <chrono>
#include <sstream>

#include "envs/common/evaluate.h"
#include "envs/common/registry.h"

namespace metarl {

nlohmann::json bayes_report(const Task& task, int64_t episodes, uint64_t seed) {
  nlohmann::json out;
  const TaskVariant* variant = find_variant(task);
  out["task"] = variant ? variant->id : task.spec().id;
  out["task_id"] = task.spec().id;
  out["episodes"] = episodes;
  out["solvers"] = nlohmann::json::array();
  std::shared_ptr<BayesSolver> reference;
  for (auto& owned : task.make_solvers()) {
    std::shared_ptr<BayesSolver> solver = std::move(owned);
    const auto start = std::chrono::steady_clock::now();
    solve_within_limits(*solver, task.spec().id);
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    BayesPolicy policy(solver);
    const EvalStats mc = evaluate(policy, task, episodes, 1000, seed, "eval", true);
    nlohmann::json s = {{"name", solver->name()},
                        {"value", solver->initial_value()},
                        {"mc_discounted_mean", mc.discounted_return.mean()},
                        {"mc_discounted_sem", mc.discounted_return.sem()},
                        {"mc_return_mean", mc.episode_return.mean()},
                        {"mc_return_sem", mc.episode_return.sem()},
                        {"seconds", seconds}};
    s["info"] = solver->info();
    if (const auto exact = solver->expected_episode_return()) s["expected_return"] = *exact;
    out["solvers"].push_back(s);
    if (!reference) reference = solver;
  }
  if (const auto baseline = task.make_baseline_policy()) {
    const EvalStats b = evaluate(*baseline, task, episodes, 1000, seed, "eval", true);
    out["baseline"] = {{"name", baseline->name()},
                       {"mc_discounted_mean", b.discounted_return.mean()},
                       {"mc_discounted_sem", b.discounted_return.sem()},
                       {"mc_return_mean", b.episode_return.mean()},
                       {"mc_return_sem", b.episode_return.sem()}};
  }
  RandomPolicy random(seed);
  const EvalStats r = evaluate(random, task, episodes, 1000, seed, "eval", false);
  out["random_discounted_mean"] = r.discounted_return.mean();
  out["random_discounted_sem"] = r.discounted_return.sem();
  out["random_return_mean"] = r.episode_return.mean();
  out["random_return_sem"] = r.episode_return.sem();
  if (variant && variant->solved_return) out["solved_threshold"] = *variant->solved_return;
  return out;
}

std::string format_bayes_report(const nlohmann::json& report) {
  std::ostringstream ss;
  ss << "task " << report["task"].get<std::string>() << " = " << report["task_id"].get<std::string>() << "  ("
     << report["episodes"].get<int64_t>() << " Monte Carlo episodes)\n";
  char buf[256];
  std::snprintf(buf, sizeof buf, "%-22s %10s %22s %22s %9s\n", "solver", "value", "MC discounted", "MC episode return",
                "solve s");
  ss << buf;
  for (const auto& s : report["solvers"]) {
    std::snprintf(buf, sizeof buf, "%-22s %10.4f %12.4f ± %-7.4f %12.4f ± %-7.4f %9.3f\n",
                  s["name"].get<std::string>().c_str(), s["value"].get<double>(), s["mc_discounted_mean"].get<double>(),
                  s["mc_discounted_sem"].get<double>(), s["mc_return_mean"].get<double>(),
                  s["mc_return_sem"].get<double>(), s["seconds"].get<double>());
    ss << buf;
    if (s.contains("expected_return")) {
      std::snprintf(buf, sizeof buf, "  %-20s exact episode return %.4f\n", "", s["expected_return"].get<double>());
      ss << buf;
    }
    // Solvers that bound the value (the pomdp task's) say how tight the bounds are and how.
    const auto& info = s["info"];
    if (info.contains("lower_bound") && info.contains("upper_bound")) {
      std::snprintf(buf, sizeof buf, "  %-20s bounds [%.6f, %.6f]", "", info["lower_bound"].get<double>(),
                    info["upper_bound"].get<double>());
      ss << buf;
      if (info.contains("horizon")) ss << "  horizon " << info["horizon"].dump();
      if (info.contains("method")) ss << "  " << info["method"].get<std::string>();
      if (info.contains("exact_infeasible"))
        ss << " (exact VI infeasible: " << info["exact_infeasible"].get<std::string>() << ")";
      if (info.contains("model")) ss << "  model: " << info["model"].get<std::string>();
      ss << "\n";
    }
  }
  if (report["solvers"].empty()) ss << "(no Bayes-optimal solver for this task: only the references below)\n";
  std::snprintf(buf, sizeof buf, "%-22s %10s %12.4f ± %-7.4f %12.4f ± %-7.4f\n", "random", "-",
                report["random_discounted_mean"].get<double>(), report["random_discounted_sem"].get<double>(),
                report["random_return_mean"].get<double>(), report["random_return_sem"].get<double>());
  ss << buf;
  if (report.contains("baseline")) {
    const auto& b = report["baseline"];
    std::snprintf(buf, sizeof buf, "%-22s %10s %12.4f ± %-7.4f %12.4f ± %-7.4f\n", b["name"].get<std::string>().c_str(),
                  "-", b["mc_discounted_mean"].get<double>(), b["mc_discounted_sem"].get<double>(),
                  b["mc_return_mean"].get<double>(), b["mc_return_sem"].get<double>());
    ss << buf;
  }
  if (report.contains("solved_threshold"))
    ss << "solved threshold (episode return, method §1.8): " << report["solved_threshold"].get<double>() << "\n";
  return ss.str();
}

}  // namespace metarl
