#include "app/sweep/report.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <limits>
#include <map>
#include <sstream>

#include "agents/kinds/kind_registry.h"
#include "agents/trainer/evaluation.h"
#include "analysis/plot/run_plots.h"
#include "analysis/plot/svg_charts.h"
#include "analysis/report/welch.h"
#include "app/sweep/sweep.h"
#include "core/error.h"
#include "core/files.h"
#include "core/stats.h"
#include "sms/analyse.h"

namespace metarl {
namespace fs = std::filesystem;

namespace {
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
const std::vector<std::string> kKindOrder = agent_kind_names();
// A kind's column head in LaTeX tables (a run of a kind no longer registered: its name).
std::string kind_label(const std::string& kind) {
  for (const AgentKindEntry& k : agent_kinds())
    if (k.name == kind) return k.label;
  return kind;
}
const std::vector<std::string> kLayers = {"bottleneck", "recurrent"};
// The paper's row order: D_o and D_s of M -> B, then of B -> M.
const std::vector<std::pair<std::string, std::string>> kDissimilarities = {
    {"D_o", "meta_to_bayes"}, {"D_s", "meta_to_bayes"}, {"D_o", "bayes_to_meta"}, {"D_s", "bayes_to_meta"}};

std::string label_of(const std::pair<std::string, std::string>& d, bool latex) {
  const bool to_bayes = d.second == "meta_to_bayes";
  if (latex)
    return "$" + d.first.substr(0, 1) + "_" + d.first.substr(2) + "^{" +
           (to_bayes ? "M \\rightarrow B" : "B \\rightarrow M") + "}$";
  return d.first + (to_bayes ? " M→B" : " B→M");
}

struct RunData {
  std::string name, group, kind;
  uint64_t seed = 0;
  bool evaluated = false;
  json eval;
  std::map<std::string, json> extra_evals;  // eval task label -> eval json
  json sms;                                 // null if not analysed
  std::string bayes_state;                  // of its sms.json (sms_bayes_state), empty if not analysed
  std::vector<double> curve_updates, curve_steps, curve_return, curve_wall;
  double train_seconds = kNaN;
  json budget;                      // {"updates", "hidden_size"} from its config.json (null entries if absent)
  std::vector<std::string> builds;  // the builds that trained it (provenance.json), in order
};

// The distinct builds named in a run's provenance.json (none when the file is absent: runs
// trained before it existed); an unreadable file is an error naming it.
std::vector<std::string> read_builds(const fs::path& file) {
  std::vector<std::string> out;
  if (!fs::exists(file)) return out;
  const json entries = load_json_file(file.string());
  if (!entries.is_array()) throw Error(file.string() + ": expected a list of {build, from_update, started}");
  for (const auto& e : entries) {
    const std::string b = e.is_object() && e.contains("build") && e["build"].is_string() ? e["build"].get<std::string>()
                                                                                         : std::string("unknown");
    if (std::find(out.begin(), out.end(), b) == out.end()) out.push_back(b);
  }
  return out;
}

struct Summary {
  RunningStats s;
  std::vector<double> values;
  void add(double v) {
    if (std::isfinite(v)) s.add(v), values.push_back(v);
  }
  // A field of eval.json; null (no Bayes reference on a task without a solver) adds nothing.
  void add(const json& v) {
    if (v.is_number()) add(v.get<double>());
  }
};

std::string pm(const Summary& x, int digits, double scale = 1.0) {
  if (x.s.count() == 0) return "–";
  char buf[96];
  if (x.s.count() == 1) {  // one seed: no spread to show
    std::snprintf(buf, sizeof buf, "%.*f", digits, x.s.mean() * scale);
    return buf;
  }
  std::snprintf(buf, sizeof buf, "%.*f ± %.*f", digits, x.s.mean() * scale, digits, x.s.stddev() * scale);
  return buf;
}

// method §1.8 for one agent kind on one variant: solved when >= 5 seeds were evaluated and the
// mean of their expected returns reaches the variant's threshold (one threshold for all runs).
struct SeedMeanVerdict {
  json solved;     // true / false, or null when it cannot be judged
  json threshold;  // null when the runs name none (or disagree)
  std::string text;
};
constexpr size_t kSeedsToJudge = 5;

SeedMeanVerdict seed_mean_verdict(const Summary& expected_return, const std::vector<double>& thresholds, size_t runs) {
  SeedMeanVerdict v;
  const bool one_threshold =
      !thresholds.empty() && thresholds.size() == runs &&
      std::all_of(thresholds.begin(), thresholds.end(), [&](double t) { return t == thresholds.front(); });
  if (!one_threshold) {
    v.text = "–";
    return v;
  }
  v.threshold = thresholds.front();
  const auto n = static_cast<size_t>(expected_return.s.count());
  const bool reaches = n > 0 && expected_return.s.mean() >= thresholds.front();
  char buf[96];
  if (n < kSeedsToJudge) {
    std::snprintf(buf, sizeof buf, "– (%zu seed%s; mean %s %g)", n, n == 1 ? "" : "s", reaches ? ">=" : "<",
                  thresholds.front());
    v.text = buf;
    return v;
  }
  v.solved = reaches;
  std::snprintf(buf, sizeof buf, "%s (>= %g)", reaches ? "yes" : "no", thresholds.front());
  v.text = buf;
  return v;
}

// The training budget of a cell's runs: their common {"updates", "hidden_size"}, or the list
// of the distinct ones when the runs differ.
json common_budget(const std::vector<const RunData*>& runs) {
  json distinct = json::array();
  for (const RunData* r : runs)
    if (std::find(distinct.begin(), distinct.end(), r->budget) == distinct.end()) distinct.push_back(r->budget);
  return distinct.size() == 1 ? distinct[0] : distinct;
}

std::string budget_text(const json& budget) {
  if (!budget.is_object() || !budget["updates"].is_number() || !budget["hidden_size"].is_number()) return "–";
  return std::to_string(budget["updates"].get<int64_t>()) + " × " +
         std::to_string(budget["hidden_size"].get<int64_t>());
}

json stats_json(const Summary& x) {
  return {{"n", x.s.count()},
          {"mean", x.s.count() ? json(x.s.mean()) : json()},
          {"std", x.s.count() ? json(x.s.stddev()) : json()},
          {"values", x.values}};
}

// metrics.csv: the env_steps and charts/episode_return columns, and the last wall_s.
void read_curve(const fs::path& csv, RunData& r) {
  if (!fs::exists(csv) || fs::file_size(csv) == 0) return;  // a run not started yet
  const MetricsTable t = read_metrics_csv(csv);
  if (t.index("env_steps") < 0 || t.index("charts/episode_return") < 0)
    throw Error(csv.string() + ": lacks env_steps or charts/episode_return");
  if (t.index("update") >= 0) r.curve_updates = t.column("update");
  r.curve_steps = t.column("env_steps");
  r.curve_return = t.column("charts/episode_return");
  r.curve_wall = t.column("wall_s");
  if (!r.curve_wall.empty()) r.train_seconds = r.curve_wall.back();
}

std::vector<std::string> kinds_in(const std::vector<RunData>& runs) {
  std::vector<std::string> out;
  for (const auto& k : kKindOrder)
    if (std::any_of(runs.begin(), runs.end(), [&](const RunData& r) { return r.kind == k; })) out.push_back(k);
  for (const auto& r : runs)
    if (std::find(out.begin(), out.end(), r.kind) == out.end()) out.push_back(r.kind);
  return out;
}

double sms_value(const json& sms, const std::string& ckpt, const std::string& layer,
                 const std::pair<std::string, std::string>& d) {
  if (sms.is_null()) return kNaN;
  const json* node = &sms;
  for (const std::string& k : {std::string("checkpoints"), ckpt, layer, d.second, d.first}) {
    if (!node->is_object() || !node->contains(k)) return kNaN;
    node = &(*node)[k];
  }
  return node->is_number() ? node->get<double>() : kNaN;
}

std::string fmt_num(double v, int digits) {
  if (!std::isfinite(v)) return "–";
  char buf[48];
  std::snprintf(buf, sizeof buf, "%.*f", digits, v);
  return buf;
}

// A run's return on its own variant (label empty) or on the further evaluation `label`;
// NaN where the run lacks it. `control_variate`: the expected return of method §1.8 instead.
double run_return(const RunData& r, const std::string& label, bool control_variate) {
  const json* e = &r.eval;
  if (!label.empty()) {
    const auto it = r.extra_evals.find(label);
    if (it == r.extra_evals.end()) return kNaN;
    e = &it->second;
  }
  const char* key = control_variate ? "return_cv_mean" : "return_mean";
  return e->contains(key) && (*e)[key].is_number() ? (*e)[key].get<double>() : kNaN;
}

std::string fmt_p(double p) {
  if (!std::isfinite(p)) return "–";
  char buf[32];
  std::snprintf(buf, sizeof buf, p < 1e-4 ? "%.1e" : "%.4f", p);
  return buf;
}

// Each kind against RL² on each variant and each further evaluation: the difference of the
// seed means and Welch's two-sided test, which the paper's claims between kinds rest on. The
// control variate is compared where every run of both cells has it (method §1.8).
void write_kind_comparison(const std::vector<RunData>& runs, const std::vector<std::string>& groups,
                           const std::vector<std::string>& kinds,
                           const std::vector<std::pair<std::string, std::string>>& eval_tasks, std::ostream& md,
                           json& sum) {
  const auto base = std::find(kinds.begin(), kinds.end(), "rl2");
  if (base == kinds.end() || kinds.size() < 2) return;
  std::vector<std::pair<std::string, std::string>> tasks = {{"", ""}};  // (label, task): "" is the own variant
  tasks.insert(tasks.end(), eval_tasks.begin(), eval_tasks.end());
  std::ostringstream rows;
  sum["kinds_compared"] = json::array();
  for (const auto& [label, task] : tasks)
    for (const auto& g : groups)
      for (const auto& k : kinds) {
        if (k == *base) continue;
        std::vector<const RunData*> cells;
        for (const auto& r : runs)
          if (r.group == g && (r.kind == k || r.kind == *base)) cells.push_back(&r);
        const std::string& task_label = label;  // a structured binding cannot be captured in C++17
        const bool cv = !cells.empty() && std::all_of(cells.begin(), cells.end(), [&](const RunData* r) {
          return std::isfinite(run_return(*r, task_label, true));
        });
        Summary a, b;
        for (const RunData* r : cells) (r->kind == k ? a : b).add(run_return(*r, label, cv));
        if (a.s.count() == 0 || b.s.count() == 0) continue;
        const WelchResult w = welch_t_test(a.values, b.values);
        const double diff = a.s.mean() - b.s.mean();
        rows << "| " << g << " | " << (label.empty() ? "its own" : "`" + task + "`") << " | " << k << " − " << *base
             << " | " << a.s.count() << " / " << b.s.count() << " | " << fmt_num(diff, 3)
             << (cv ? " (control variate)" : "") << " | " << fmt_num(w.t, 2) << " | " << fmt_num(w.df, 1) << " | "
             << fmt_p(w.p) << " |\n";
        sum["kinds_compared"].push_back({{"variant", g},
                                         {"task", label.empty() ? json() : json(task)},
                                         {"agent", k},
                                         {"against", *base},
                                         {"n", {a.s.count(), b.s.count()}},
                                         {"difference", diff},
                                         {"control_variate", cv},
                                         {"t", std::isfinite(w.t) ? json(w.t) : json()},
                                         {"df", std::isfinite(w.df) ? json(w.df) : json()},
                                         {"p", std::isfinite(w.p) ? json(w.p) : json()}});
      }
  if (rows.str().empty()) return;
  md << "\n## Kinds compared (returns, Welch's t-test, two-sided)\n\n"
     << "| variant | evaluated on | kinds | seeds | difference of the means | t | df | p |\n"
     << "|---|---|---|---|---|---|---|---|\n"
     << rows.str();
}

// Which builds trained the evaluated runs (each run's provenance.json), so a report names the
// binary behind its numbers; runs from before provenance.json are counted as not recorded.
void write_builds(const std::vector<RunData>& runs, std::ostream& md, json& sum) {
  std::vector<std::pair<std::string, int>> builds;
  int unrecorded = 0;
  for (const RunData& r : runs) {
    if (r.builds.empty()) ++unrecorded;
    for (const std::string& b : r.builds) {
      auto it = std::find_if(builds.begin(), builds.end(), [&](const auto& x) { return x.first == b; });
      if (it == builds.end())
        builds.emplace_back(b, 1);
      else
        ++it->second;
    }
  }
  sum["builds"] = json::array();
  for (const auto& [b, n] : builds) sum["builds"].push_back({{"build", b}, {"runs", n}});
  sum["builds_not_recorded"] = unrecorded;
  if (builds.empty()) return;  // older runs only: nothing to name
  md << "Trained by";
  for (size_t i = 0; i < builds.size(); ++i)
    md << (i ? "; " : " ") << builds[i].first << " (" << builds[i].second
       << (builds[i].second == 1 ? " run)" : " runs)");
  if (unrecorded) md << "; not recorded for " << unrecorded << (unrecorded == 1 ? " run" : " runs");
  md << ".\n\n";
}

// Learning speed, the oracle transfer's question (method §5.2b: which kind adapts faster), from a
// run's training curve: the mean training return over its logging rows (the area under the curve
// per row; comparable between runs of one budget and log interval); the first update at which
// the mean of the last kSpeedWindow rows reaches kSpeedFraction of the run's Bayes return (NaN
// when it never does, or when the task has no positive Bayes return to take a fraction of); and
// the time to solve (method §1.8): the first update, and the wall time there, at which that mean
// reaches the variant's solved threshold (the sampled training return, like the threshold).
constexpr size_t kSpeedWindow = 5;
constexpr double kSpeedFraction = 0.9;
constexpr size_t kNever = std::numeric_limits<size_t>::max();

double curve_mean(const RunData& r) {
  if (r.curve_return.empty()) return kNaN;
  RunningStats s;
  for (double v : r.curve_return) s.add(v);
  return s.mean();
}

// The first logging row at which the mean of the last kSpeedWindow rows reaches `target`.
size_t first_row_reaching(const RunData& r, double target) {
  double window_sum = 0;
  for (size_t i = 0; i < r.curve_return.size(); ++i) {
    window_sum += r.curve_return[i];
    if (i >= kSpeedWindow) window_sum -= r.curve_return[i - kSpeedWindow];
    if (i + 1 >= kSpeedWindow && window_sum / kSpeedWindow >= target) return i;
  }
  return kNever;
}

// Whether a run has what the updates-to-a-fraction measure needs: a positive Bayes return
// (90% of a negative one is no target) and the update column.
bool has_speed_target(const RunData& r) {
  const json& bayes = r.eval.at("bayes_return");
  return bayes.is_number() && bayes.get<double>() > 0 && r.curve_updates.size() == r.curve_return.size();
}

double updates_to_fraction_of_bayes(const RunData& r) {
  if (!has_speed_target(r)) return kNaN;
  const size_t i = first_row_reaching(r, kSpeedFraction * r.eval.at("bayes_return").get<double>());
  return i == kNever ? kNaN : r.curve_updates[i];
}

// Whether the time to solve can be judged: a threshold in eval.json, the update and wall columns.
bool has_solve_target(const RunData& r) {
  return r.eval.contains("solved_threshold") && r.eval["solved_threshold"].is_number() &&
         r.curve_updates.size() == r.curve_return.size() && r.curve_wall.size() == r.curve_return.size();
}

// {updates, wall seconds} at the time to solve; NaNs when the run never got there.
std::pair<double, double> time_to_solve(const RunData& r) {
  if (!has_solve_target(r)) return {kNaN, kNaN};
  const size_t i = first_row_reaching(r, r.eval["solved_threshold"].get<double>());
  return i == kNever ? std::pair{kNaN, kNaN} : std::pair{r.curve_updates[i], r.curve_wall[i]};
}

// One Welch row of a comparison table: `measure` of cell a (named a_name) against cell b; the
// difference of the means in the table's units (`scale` times the raw values).
void comparison_row(const std::string& g, const std::string& measure, const std::string& a_name,
                    const std::string& b_name, const Summary& a, const Summary& b, double scale, std::ostream& rows,
                    json& out) {
  if (a.s.count() == 0 || b.s.count() == 0) return;
  const WelchResult w = welch_t_test(a.values, b.values);
  const double diff = a.s.mean() - b.s.mean();
  rows << "| " << g << " | " << measure << " | " << a_name << " − " << b_name << " | " << a.s.count() << " / "
       << b.s.count() << " | " << fmt_num(diff * scale, 3) << " | " << fmt_num(w.t, 2) << " | " << fmt_num(w.df, 1)
       << " | " << fmt_p(w.p) << " |\n";
  out.push_back({{"variant", g},
                 {"measure", measure},
                 {"a", a_name},
                 {"b", b_name},
                 {"n", {a.s.count(), b.s.count()}},
                 {"difference", diff},
                 {"t", std::isfinite(w.t) ? json(w.t) : json()},
                 {"df", std::isfinite(w.df) ? json(w.df) : json()},
                 {"p", std::isfinite(w.p) ? json(w.p) : json()}});
}

const char* kComparisonHead =
    "| variant | measure | cells | seeds | difference of the means | t | df | p |\n"
    "|---|---|---|---|---|---|---|---|\n";

// How many runs of a cell reached a target, of those that could be judged ("–" when none could).
std::string reached_text(size_t reached, size_t judged) {
  return judged ? std::to_string(reached) + "/" + std::to_string(judged) : "–";
}

// One cell of the learning-speed table: the runs of one variant and kind.
struct SpeedCell {
  size_t n = 0, judged = 0, judged_solve = 0;  // runs; runs with a 90% target; runs with a threshold
  Summary mean, updates, solve_updates, solve_seconds;
  SpeedCell(const std::vector<RunData>& runs, const std::string& g, const std::string& k) {
    for (const RunData& r : runs)
      if (r.group == g && r.kind == k) {
        ++n, judged += has_speed_target(r), judged_solve += has_solve_target(r);
        mean.add(curve_mean(r)), updates.add(updates_to_fraction_of_bayes(r));
        const auto [u, s] = time_to_solve(r);
        solve_updates.add(u), solve_seconds.add(s);
      }
  }
  size_t reached() const { return static_cast<size_t>(updates.s.count()); }
  size_t solved() const { return static_cast<size_t>(solve_updates.s.count()); }
};

void write_speed_row(const std::string& g, const std::string& k, const SpeedCell& c, std::ostream& md, json& out) {
  md << "| " << g << " | " << k << " | " << c.n << " | " << pm(c.mean, 3) << " | "
     << reached_text(c.reached(), c.judged) << " | "
     << (c.reached() ? pm(c.updates, 0)
         : c.judged  ? "never"
                     : "– (no positive Bayes return)")
     << " | " << reached_text(c.solved(), c.judged_solve) << " | "
     << (c.solved()       ? pm(c.solve_updates, 0)
         : c.judged_solve ? "never"
                          : "–")
     << " | " << (c.solved() ? pm(c.solve_seconds, 1) : "–") << " |\n";
  out.push_back({{"variant", g},
                 {"agent", k},
                 {"seeds", c.n},
                 {"curve_mean_return", stats_json(c.mean)},
                 {"reached", c.reached()},
                 {"judged", c.judged},
                 {"updates_to_fraction", stats_json(c.updates)},
                 {"fraction_of_bayes", kSpeedFraction},
                 {"solved", c.solved()},
                 {"judged_solve", c.judged_solve},
                 {"updates_to_solve", stats_json(c.solve_updates)},
                 {"seconds_to_solve", stats_json(c.solve_seconds)}});
}

// The learning-speed table (per variant and kind) and each kind against RL² on both measures;
// the updates are compared only where every run of both kinds reached the fraction.
void write_learning_speed(const std::vector<RunData>& runs, const std::vector<std::string>& groups,
                          const std::vector<std::string>& kinds, std::ostream& md, json& sum) {
  if (std::none_of(runs.begin(), runs.end(), [](const RunData& r) { return !r.curve_return.empty(); })) return;
  md << "\n## Learning speed (training curves)\n\nThe mean training return over each run's logging rows (the area "
        "under its curve); the first update at which the mean of the last "
     << kSpeedWindow << " rows reaches " << kSpeedFraction * 100
     << "% of the Bayes-optimal return; and the time to solve (method §1.8): the first update, and the training "
        "wall time there, at which that mean reaches the variant's solved threshold.\n\n"
     << "| variant | agent | seeds | training-curve mean return | reached " << kSpeedFraction * 100
     << "% of Bayes | updates to reach it | reached the threshold | updates to solve | train s to solve "
        "|\n|---|---|---|---|---|---|---|---|---|\n";
  sum["learning_speed"] = json::array();
  for (const auto& g : groups)
    for (const auto& k : kinds) {
      const SpeedCell c(runs, g, k);
      if (c.n) write_speed_row(g, k, c, md, sum["learning_speed"]);
    }
  const auto base = std::find(kinds.begin(), kinds.end(), "rl2");
  if (base == kinds.end()) return;
  std::ostringstream rows;
  sum["learning_speed_compared"] = json::array();
  for (const auto& g : groups)
    for (const auto& k : kinds) {
      if (k == *base) continue;
      const SpeedCell a(runs, g, k), b(runs, g, *base);
      comparison_row(g, "training-curve mean return", k, *base, a.mean, b.mean, 1.0, rows,
                     sum["learning_speed_compared"]);
      if (a.reached() == a.n && b.reached() == b.n)
        comparison_row(g, "updates to reach the fraction", k, *base, a.updates, b.updates, 1.0, rows,
                       sum["learning_speed_compared"]);
    }
  if (rows.str().empty()) return;
  md << "\n" << kComparisonHead << rows.str();
}
}  // namespace

// The runs of one report (one or several sweeps) and how they group.
struct ReportRuns {
  std::vector<RunData> runs;
  std::vector<std::string> missing, groups, kinds;
  json failed = json::array();  // runs whose last attempt failed: {run, stage, error}
  std::string name;
  std::string bayes_state;  // the one Bayes state of every analysed run; empty if none is
  size_t total_runs = 0;
  std::vector<std::pair<std::string, std::string>> eval_tasks;  // over all the sweeps
  std::vector<const RunData*> select(const std::string& group, const std::string& kind) const {
    std::vector<const RunData*> out;
    for (const auto& r : runs)
      if (r.group == group && r.kind == kind) out.push_back(&r);
    return out;
  }
};

// SMS values computed against different Bayes states measure different things: pooling or
// comparing them would decide nothing, so a report holds runs of one state only.
std::string common_bayes_state(const std::vector<RunData>& runs, const std::string& sweep) {
  std::map<std::string, std::vector<std::string>> by_state;
  for (const RunData& r : runs)
    if (!r.bayes_state.empty()) by_state[r.bayes_state].push_back(r.name);
  if (by_state.size() <= 1) return by_state.empty() ? std::string() : by_state.begin()->first;
  std::string listing;
  for (const auto& [state, names] : by_state) {
    listing += "\n  " + state + " (" + std::to_string(names.size()) + "): " + names.front();
    if (names.size() > 1) listing += ", " + names[1] + (names.size() > 2 ? ", ..." : "");
  }
  throw Error("report: sweep " + sweep +
              ": its runs were analysed against different Bayes states, whose SMS "
              "values cannot be pooled or compared:" +
              listing +
              "\nanalyse them again with one analysis.bayes_state (scripts/reanalyse.sh SWEEP COPY --set "
              "analysis.bayes_state=belief) and report that copy");
}

ReportRuns load_report_runs(const std::vector<fs::path>& sweep_dirs) {
  ReportRuns d;
  auto& runs = d.runs;
  auto& missing = d.missing;
  auto& groups = d.groups;
  auto& failed = d.failed;
  auto& name = d.name;
  auto& total_runs = d.total_runs;
  auto& eval_tasks = d.eval_tasks;
  std::vector<std::string> labels;  // each sweep's label: its name, or its directory if names repeat
  for (const fs::path& sweep_dir : sweep_dirs) {
    const SweepSpec spec = load_sweep_dir(sweep_dir);
    std::string label = spec.name;
    if (std::find(labels.begin(), labels.end(), label) != labels.end())
      label = fs::absolute(sweep_dir).lexically_normal().string();
    labels.push_back(label);
    name += (name.empty() ? "" : " + ") + label;
    total_runs += spec.runs.size();
    for (const auto& t : spec.eval_tasks)
      if (std::find(eval_tasks.begin(), eval_tasks.end(), t) == eval_tasks.end()) eval_tasks.push_back(t);
    for (const SweepRun& run : spec.runs) {
      const fs::path dir = run_dir_of(sweep_dir, run);
      RunData r;
      r.name = run.name;
      for (const auto& axis : spec.axis_names) {
        if (axis == "seed" || axis == "agent" || axis == "agent.kind") continue;
        r.group += (r.group.empty() ? "" : " ") + run_name_part(axis, run.axes.at(axis));
      }
      if (fs::exists(dir / kFailedFile)) {
        json f = json::object();
        try {
          f = load_json_file((dir / kFailedFile).string());
        } catch (const Error& e) {
          f = {{"stage", "?"}, {"error", e.what()}};
        }
        failed.push_back({{"run", run.name}, {"stage", f.value("stage", "?")}, {"error", f.value("error", "?")}});
      }
      if (!fs::exists(dir / "eval.json")) {
        if (!fs::exists(dir / kFailedFile)) missing.push_back(run.name);
        continue;
      }
      const json config = load_json_file((dir / "config.json").string());
      r.kind = config.at("agent").at("kind").get<std::string>();
      // A kind trained by another algorithm than the paper's A2C is its own row.
      const std::string algorithm =
          config.contains("train") ? config["train"].value("algorithm", std::string("a2c")) : std::string("a2c");
      if (algorithm != "a2c") r.kind += " (" + algorithm + ")";
      if (sweep_dirs.size() > 1) r.kind += " [" + label + "]";
      r.seed = config.at("seed").get<uint64_t>();
      r.budget = {{"updates", config.contains("train") ? config["train"].value("updates", json()) : json()},
                  {"hidden_size", config["agent"].value("hidden_size", json())}};
      r.eval = load_json_file((dir / "eval.json").string());
      if (r.group.empty()) r.group = r.eval.at("task").get<std::string>();
      for (const auto& [label, task] : spec.eval_tasks) {
        const fs::path f = dir / eval_file_name("final", task);
        if (fs::exists(f)) r.extra_evals[label] = load_json_file(f.string());
      }
      if (fs::exists(dir / "analysis" / "sms.json")) {
        const std::string file = (dir / "analysis" / "sms.json").string();
        r.sms = load_json_file(file);
        try {
          r.bayes_state = sms_bayes_state(r.sms);
        } catch (const Error& e) {
          throw Error(file + ": " + e.what());
        }
      }
      read_curve(dir / "metrics.csv", r);
      r.builds = read_builds(dir / "provenance.json");
      r.evaluated = true;
      if (std::find(groups.begin(), groups.end(), r.group) == groups.end()) groups.push_back(r.group);
      runs.push_back(std::move(r));
    }
  }
  if (runs.empty()) throw Error("report: no run of " + name + " has been evaluated yet");
  d.kinds = kinds_in(runs);
  d.bayes_state = common_bayes_state(runs, name);
  return d;
}

void write_returns(const ReportRuns& d, std::ostringstream& md, json& sum) {
  const auto& groups = d.groups;
  const auto& kinds = d.kinds;
  auto select = [&](const std::string& group, const std::string& kind) { return d.select(group, kind); };
  // ---- returns ----
  md << "## Returns (final checkpoint, sampled policy)\n\n"
     << "| variant | agent | seeds | return | gap to Bayes | return (control variate) | Bayes-optimal | random | "
        "normalized score | runs solved | solved (§1.8) | train s | budget (updates × units) |\n"
     << "|---|---|---|---|---|---|---|---|---|---|---|---|---|\n";
  sum["returns"] = json::array();
  for (const auto& g : groups)
    for (const auto& k : kinds) {
      const auto sel = select(g, k);
      if (sel.empty()) continue;
      Summary ret, gap, cv, bayes, random, norm, secs;
      int solved = 0, judged = 0;
      std::vector<double> thresholds;
      for (const RunData* r : sel) {
        if (r->eval.contains("solved_threshold") && r->eval["solved_threshold"].is_number())
          thresholds.push_back(r->eval["solved_threshold"].get<double>());
        ret.add(r->eval.at("return_mean").get<double>());
        if (r->eval.at("bayes_return").is_number())
          gap.add(r->eval["bayes_return"].get<double>() - r->eval.at("return_mean").get<double>());
        // Only where eval knew the exact Bayes return (the bandit): see compare_with_references.
        if (r->eval.contains("return_cv_mean")) cv.add(r->eval["return_cv_mean"].get<double>());
        bayes.add(r->eval.at("bayes_return"));
        random.add(r->eval.at("random_return"));
        norm.add(r->eval.at("normalized_score"));
        secs.add(r->train_seconds);
        if (r->eval.contains("solved") && r->eval["solved"].is_boolean())
          ++judged, solved += r->eval["solved"].get<bool>();
      }
      const std::string solved_text = judged ? std::to_string(solved) + "/" + std::to_string(judged) : "–";
      const bool all_cv = cv.s.count() == static_cast<int64_t>(sel.size());
      // method §1.8: the kind solves the variant when the mean over >= 5 seeds of its runs'
      // expected returns (the control variate where every run has it) reaches the threshold.
      const SeedMeanVerdict verdict = seed_mean_verdict(all_cv ? cv : ret, thresholds, sel.size());
      const json budget = common_budget(sel);
      md << "| " << g << " | " << k << " | " << sel.size() << " | " << pm(ret, 2) << " | " << pm(gap, 3) << " | "
         << (all_cv ? pm(cv, 3) : "–") << " | " << pm(bayes, 2) << " | " << pm(random, 2) << " | " << pm(norm, 3)
         << " | " << solved_text << " | " << verdict.text << " | " << fmt_num(secs.s.mean(), 1) << " | "
         << budget_text(budget) << " |\n";
      sum["returns"].push_back({{"variant", g},
                                {"agent", k},
                                {"return", stats_json(ret)},
                                {"gap_to_bayes", stats_json(gap)},
                                {"return_cv", all_cv ? stats_json(cv) : json(nullptr)},
                                {"bayes_return", stats_json(bayes)},
                                {"random_return", stats_json(random)},
                                {"normalized_score", stats_json(norm)},
                                {"solved", solved},
                                {"judged", judged},
                                {"solved_seed_mean", verdict.solved},
                                {"threshold", verdict.threshold},
                                {"budget", budget},
                                {"train_seconds", stats_json(secs)}});
    }
}

void write_other_tasks(const ReportRuns& d, std::ostringstream& md, json& sum) {
  const auto& eval_tasks = d.eval_tasks;
  const auto& groups = d.groups;
  const auto& kinds = d.kinds;
  auto select = [&](const std::string& group, const std::string& kind) { return d.select(group, kind); };
  // ---- further evaluations (e.g. zero-shot generalization) ----
  if (!eval_tasks.empty()) {
    md << "\n## Evaluations on other tasks\n\n| variant | agent | evaluated on | seeds | return | Bayes-optimal | "
          "normalized score |\n"
       << "|---|---|---|---|---|---|---|\n";
    sum["other_tasks"] = json::array();
    for (const auto& [label, task] : eval_tasks)
      for (const auto& g : groups)
        for (const auto& k : kinds) {
          Summary ret, bayes, norm;
          for (const RunData* r : select(g, k)) {
            const auto it = r->extra_evals.find(label);
            if (it == r->extra_evals.end()) continue;
            ret.add(it->second.at("return_mean").get<double>());
            bayes.add(it->second.at("bayes_return"));
            norm.add(it->second.at("normalized_score"));
          }
          if (ret.s.count() == 0) continue;
          md << "| " << g << " | " << k << " | `" << task << "` | " << ret.s.count() << " | " << pm(ret, 2) << " | "
             << pm(bayes, 2) << " | " << pm(norm, 3) << " |\n";
          sum["other_tasks"].push_back({{"variant", g},
                                        {"agent", k},
                                        {"task", task},
                                        {"label", label},
                                        {"return", stats_json(ret)},
                                        {"bayes_return", stats_json(bayes)},
                                        {"normalized_score", stats_json(norm)}});
        }
  }
}

// One variant's SMS table (Markdown and LaTeX), bold as the report's legend says.
void write_sms_table(const ReportRuns& d, const std::string& g, std::ostringstream& md, std::ostringstream& tex,
                     json& sum) {
  const auto& kinds = d.kinds;
  auto select = [&](const std::string& group, const std::string& kind) { return d.select(group, kind); };
  std::vector<std::string> ks;
  for (const auto& k : kinds)
    for (const RunData* r : select(g, k))
      if (!r->sms.is_null() && std::find(ks.begin(), ks.end(), k) == ks.end()) ks.push_back(k);
  if (ks.empty()) return;
  md << "\n### " << g << "\n\n| |";
  for (const auto& layer : kLayers)
    for (const auto& k : ks) md << " " << k << " " << layer << " |";
  md << "\n|---|";
  for (size_t i = 0; i < ks.size() * kLayers.size(); ++i) md << "---|";
  md << "\n";
  tex << "\\begin{tabular}{l" << std::string(ks.size() * 2, 'c') << "}\n\\toprule\n\\multicolumn{" << ks.size() * 2 + 1
      << "}{c}{\\textbf{" << g << "} (unit: 1e-2)} \\\\\n";
  for (const auto& layer : kLayers) {
    (void)layer;
    for (const auto& k : ks) tex << " & " << kind_label(k);
  }
  tex << " \\\\\n & \\multicolumn{" << ks.size() << "}{c}{Bottleneck} & \\multicolumn{" << ks.size()
      << "}{c}{Recurrent} \\\\\n";
  for (const auto& d : kDissimilarities) {
    md << "| " << label_of(d, false) << " |";
    tex << label_of(d, true);
    for (const auto& layer : kLayers) {
      std::vector<Summary> trained(ks.size()), untrained(ks.size());
      for (size_t i = 0; i < ks.size(); ++i)
        for (const RunData* r : select(g, ks[i])) {
          trained[i].add(sms_value(r->sms, "final", layer, d));
          untrained[i].add(sms_value(r->sms, "untrained", layer, d));
        }
      size_t best = 0;
      for (size_t i = 1; i < ks.size(); ++i)
        if (trained[i].s.count() && (!trained[best].s.count() || trained[i].s.mean() < trained[best].s.mean()))
          best = i;
      for (size_t i = 0; i < ks.size(); ++i) {
        const WelchResult vs_untrained = welch_t_test(trained[i].values, untrained[i].values);
        const WelchResult vs_best = welch_t_test(trained[i].values, trained[best].values);
        const bool better_than_untrained = trained[i].s.count() && untrained[i].s.count() &&
                                           trained[i].s.mean() < untrained[i].s.mean() && vs_untrained.p < 0.05;
        const bool near_best = i == best || !(vs_best.p < 0.05);
        const bool bold = better_than_untrained && near_best;
        const std::string cell = pm(trained[i], 2, 100.0);
        md << " " << (bold ? "**" + cell + "**" : cell) << " |";
        std::string tcell = cell;
        const auto at = tcell.find(" ± ");
        if (at != std::string::npos) tcell.replace(at, 4, "±");
        tex << " & " << (bold ? "\\textbf{" + tcell + "}" : tcell);
        sum["sms"].push_back({{"variant", g},
                              {"agent", ks[i]},
                              {"layer", layer},
                              {"measure", d.first},
                              {"direction", d.second},
                              {"trained", stats_json(trained[i])},
                              {"untrained", stats_json(untrained[i])},
                              {"p_vs_untrained", vs_untrained.p},
                              {"p_vs_best", i == best ? json() : json(vs_best.p)},
                              {"bold", bold}});
      }
    }
    md << "\n";
    tex << " \\\\\n";
  }
  // The untrained models, for reference.
  md << "| *untrained models* |" << [&] {
    std::string cells;
    for (size_t i = 0; i < ks.size() * kLayers.size(); ++i) cells += " |";
    return cells;
  }() << "\n";
  for (const auto& d : kDissimilarities) {
    md << "| " << label_of(d, false) << " |";
    for (const auto& layer : kLayers)
      for (const auto& k : ks) {
        Summary u;
        for (const RunData* r : select(g, k)) u.add(sms_value(r->sms, "untrained", layer, d));
        md << " " << pm(u, 2, 100.0) << " |";
      }
    md << "\n";
  }
  tex << "\\bottomrule\n\\end{tabular}\n\n";
}

// The SMS comparisons the paper's claims rest on (final checkpoints, D_s in both directions,
// units of 1e-2): each kind's bottleneck against RL²'s and each ablation's against the predictive
// agent's (C3, C7), and each kind's recurrent layer against its own bottleneck (C4).
void write_sms_comparisons(const ReportRuns& d, std::ostringstream& md, json& sum) {
  auto values = [&](const std::string& g, const std::string& k, const std::string& layer, const std::string& dir) {
    Summary s;
    for (const RunData* r : d.select(g, k)) s.add(sms_value(r->sms, "final", layer, {"D_s", dir}));
    return s;
  };
  std::ostringstream rows;
  json& out = sum["sms_compared"] = json::array();
  for (const auto& g : d.groups)
    for (const std::string dir : {"bayes_to_meta", "meta_to_bayes"}) {
      const std::string measure = dir == "bayes_to_meta" ? "D_s B→M" : "D_s M→B";
      for (const auto& k : d.kinds) {
        const Summary bottleneck = values(g, k, "bottleneck", dir);
        for (const std::string base : {"rl2", "predictive"})
          if (k != "rl2" && k != base)
            comparison_row(g, measure, k + " bottleneck", base + " bottleneck", bottleneck,
                           values(g, base, "bottleneck", dir), 100.0, rows, out);
        comparison_row(g, measure, k + " recurrent", k + " bottleneck", values(g, k, "recurrent", dir), bottleneck,
                       100.0, rows, out);
      }
    }
  if (rows.str().empty()) return;
  md << "\n### Compared (Welch's t-test, two-sided; differences in units of 1e-2)\n\n" << kComparisonHead << rows.str();
}

// Each kind's dissimilarity over the predictive model's mean bottleneck one, pooled.
void write_pooled_sms(const ReportRuns& d, const fs::path& out_dir, SweepReport& rep, std::ostringstream& md,
                      json& sum) {
  const auto& name = d.name;
  const auto& groups = d.groups;
  const auto& kinds = d.kinds;
  auto select = [&](const std::string& group, const std::string& kind) { return d.select(group, kind); };
  // ---- pooled view: each kind's dissimilarity over the predictive model's mean bottleneck one ----
  if (std::find(kinds.begin(), kinds.end(), "predictive") != kinds.end()) {
    md << "\n## Pooled SMS view (method §4.6)\n\nEach final-checkpoint dissimilarity divided by the predictive "
          "model's mean bottleneck dissimilarity of the same measure and variant, pooled over variants and "
          "seeds.\n\n| kind |";
    std::vector<std::string> bars;
    for (const auto& layer : kLayers)
      for (const auto& d : kDissimilarities) {
        md << " " << label_of(d, false) << " " << layer << " |";
        bars.push_back(label_of(d, false) + "\n" + layer);
      }
    md << "\n|---|" << [&] {
      std::string s;
      for (size_t i = 0; i < bars.size(); ++i) s += "---|";
      return s;
    }() << "\n";
    BarChart chart;
    chart.title = "SMS dissimilarities relative to the predictive bottleneck (" + name + ")";
    chart.y_label = "dissimilarity / predictive bottleneck mean";
    chart.groups = bars;
    chart.nonnegative = true;  // dissimilarities
    sum["pooled"] = json::array();
    for (const auto& k : kinds) {
      std::vector<double> values, errors;
      md << "| " << k << " |";
      for (const auto& layer : kLayers)
        for (const auto& d : kDissimilarities) {
          Summary pooled;
          for (const auto& g : groups) {
            Summary ref;
            for (const RunData* r : select(g, "predictive")) ref.add(sms_value(r->sms, "final", "bottleneck", d));
            if (!ref.s.count() || !(ref.s.mean() > 0)) continue;
            for (const RunData* r : select(g, k)) pooled.add(sms_value(r->sms, "final", layer, d) / ref.s.mean());
          }
          values.push_back(pooled.s.count() ? pooled.s.mean() : kNaN);
          errors.push_back(pooled.s.count() ? pooled.s.stddev() : kNaN);
          md << " " << pm(pooled, 2) << " |";
          sum["pooled"].push_back({{"agent", k},
                                   {"layer", layer},
                                   {"measure", d.first},
                                   {"direction", d.second},
                                   {"relative", stats_json(pooled)}});
        }
      md << "\n";
      chart.series.push_back(k);
      chart.value.push_back(values);
      chart.error.push_back(errors);
    }
    fs::create_directories(out_dir);
    for (const fs::path& f : write_picture_files(out_dir / "sms_pooled.svg", render_svg(chart)))
      rep.figures.push_back(f);
    md << "\n![pooled SMS view](sms_pooled.svg)\n";
  }
}

void write_curves(const ReportRuns& d, const fs::path& out_dir, SweepReport& rep, std::ostringstream& md) {
  const auto& name = d.name;
  const auto& groups = d.groups;
  const auto& kinds = d.kinds;
  auto select = [&](const std::string& group, const std::string& kind) { return d.select(group, kind); };
  // ---- learning curves ----
  md << "\n## Learning curves\n\nTraining return (sampled policy, mean of each logging interval) against env steps, "
        "mean ± std over seeds; dashed: the Bayes-optimal and random returns of the final evaluations.\n\n";
  fs::create_directories(out_dir);
  for (const auto& g : groups) {
    LineChart chart;
    chart.title = g + " (" + name + ")";
    chart.x_label = "env steps";
    chart.y_label = "episode return";
    Summary bayes, random;
    for (const auto& k : kinds) {
      const auto sel = select(g, k);
      if (sel.empty()) continue;
      size_t rows = std::numeric_limits<size_t>::max();
      for (const RunData* r : sel) rows = std::min(rows, r->curve_steps.size());
      LineSeries s;
      s.name = k + " (" + std::to_string(sel.size()) + (sel.size() == 1 ? " seed)" : " seeds)");
      for (size_t i = 0; i < rows; ++i) {
        RunningStats x, y;
        for (const RunData* r : sel) x.add(r->curve_steps[i]), y.add(r->curve_return[i]);
        s.x.push_back(x.mean());
        s.mean.push_back(y.mean());
        s.lo.push_back(y.mean() - y.stddev());
        s.hi.push_back(y.mean() + y.stddev());
      }
      for (const RunData* r : sel) bayes.add(r->eval.at("bayes_return")), random.add(r->eval.at("random_return"));
      chart.series.push_back(std::move(s));
    }
    if (bayes.s.count() > 0) chart.references.push_back({"Bayes-optimal", bayes.s.mean()});
    chart.references.push_back({"random", random.s.mean()});
    std::string file = "curves_";
    for (char c : g) file += std::isalnum(static_cast<unsigned char>(c)) || c == '.' || c == '-' ? c : '_';
    const fs::path f = out_dir / (file + ".svg");
    for (const fs::path& written : write_picture_files(f, render_svg(chart))) rep.figures.push_back(written);
    md << "![" << g << "](" << f.filename().string() << ")\n";
  }
}

SweepReport write_sweep_report(const std::vector<fs::path>& sweep_dirs, const fs::path& out_dir) {
  if (sweep_dirs.empty()) throw Error("report: no sweep directory given");
  const ReportRuns d = load_report_runs(sweep_dirs);
  const auto& runs = d.runs;
  const auto& missing = d.missing;
  const auto& failed = d.failed;
  const auto& name = d.name;
  SweepReport rep;
  json& sum = rep.summary;
  sum["sweep"] = name;
  sum["runs"] = d.total_runs;
  sum["evaluated"] = runs.size();
  sum["missing"] = missing;
  sum["failed"] = failed;
  std::ostringstream md, tex;
  md << "# Sweep `" << name << "`\n\n" << runs.size() << " of " << d.total_runs << " runs evaluated";
  if (!missing.empty()) md << " (not yet: " << missing.size() << ")";
  if (!failed.empty()) md << " (**failed: " << failed.size() << "**, listed at the end)";
  md << ". Mean ± std over seeds.\n\n";
  write_builds(runs, md, sum);
  write_returns(d, md, sum);
  write_other_tasks(d, md, sum);
  write_kind_comparison(runs, d.groups, d.kinds, d.eval_tasks, md, sum);
  write_learning_speed(runs, d.groups, d.kinds, md, sum);
  const bool any_sms = std::any_of(runs.begin(), runs.end(), [](const RunData& r) { return !r.sms.is_null(); });
  if (any_sms) {
    md << "\n## State machine simulation (units of 1e-2)\n\n"
       << "Final checkpoints. **Bold**: the trained model's dissimilarity is lower than its untrained model's "
          "(Welch's t-test, p < 0.05) and not significantly higher than the best trained kind's in that row "
          "(p ≥ 0.05 against it, or it is the best).\n";
    md << "Bayes state: " << (d.bayes_state == "belief" ? "the belief alone" : "the belief, then the steps-to-go")
       << " (`analysis.bayes_state` " << d.bayes_state << ", method §2).\n";
    sum["bayes_state"] = d.bayes_state;
    tex << "% metarl report: SMS tables of sweep " << name << " (units of 1e-2; bold as in report.md)\n";
    sum["sms"] = json::array();
    for (const auto& g : d.groups) write_sms_table(d, g, md, tex, sum);
    write_sms_comparisons(d, md, sum);
    write_pooled_sms(d, out_dir, rep, md, sum);
  }
  write_curves(d, out_dir, rep, md);
  if (!missing.empty()) {
    md << "\nNot evaluated yet:";
    for (const auto& m : missing) md << " `" << m << "`";
    md << "\n";
  }
  if (!failed.empty()) {
    md << "\n## Failed runs\n\n";
    for (const auto& f : failed) {
      const std::string error = f["error"].get<std::string>();
      md << "- `" << f["run"].get<std::string>() << "` (" << f["stage"].get<std::string>()
         << "): " << error.substr(0, error.find('\n')) << "\n";
    }
  }
  rep.markdown = md.str();
  rep.latex = tex.str();
  write_file_atomic(out_dir / "report.md", rep.markdown);
  write_file_atomic(out_dir / "report.json", sum.dump(2) + "\n");
  if (any_sms) write_file_atomic(out_dir / "sms_tables.tex", rep.latex);
  return rep;
}

}  // namespace metarl
