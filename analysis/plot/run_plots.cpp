#include "analysis/plot/run_plots.h"

#include <spawn.h>
#include <spdlog/spdlog.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cstdlib>
#include <fstream>
#include <mutex>
#include <nlohmann/json.hpp>
#include <sstream>

#include "analysis/plot/svg_charts.h"
#include "analysis/report/compare.h"
#include "core/error.h"
#include "core/files.h"
#include "envs/common/registry.h"

extern char** environ;

namespace metarl {
namespace fs = std::filesystem;

int MetricsTable::index(const std::string& name) const {
  const auto it = std::find(columns.begin(), columns.end(), name);
  return it == columns.end() ? -1 : static_cast<int>(it - columns.begin());
}

std::vector<double> MetricsTable::column(const std::string& name) const {
  const int k = index(name);
  std::vector<double> out;
  if (k < 0) return out;
  for (const auto& row : rows) out.push_back(row[static_cast<size_t>(k)]);
  return out;
}

MetricsTable read_metrics_csv(const fs::path& csv) {
  std::ifstream in(csv);
  if (!in) throw Error("cannot open " + csv.string());
  MetricsTable t;
  std::string line;
  if (!std::getline(in, line)) throw Error(csv.string() + ": empty (no header)");
  std::stringstream hs(line);
  for (std::string c; std::getline(hs, c, ',');) t.columns.push_back(c);
  while (std::getline(in, line)) {
    std::vector<double> v;
    std::stringstream ls(line);
    for (std::string c; std::getline(ls, c, ',');) v.push_back(std::strtod(c.c_str(), nullptr));
    if (v.size() == t.columns.size()) t.rows.push_back(std::move(v));
  }
  return t;
}

namespace {

// What a curve is called on its axis.
std::string metric_label(const std::string& column) {
  if (column == "charts/episode_return") return "episode return (training episodes)";
  if (column == "charts/discounted_return") return "discounted return";
  if (column == "charts/episode_length") return "episode length";
  return column;
}

bool plotted(const std::string& column) {
  return column == "charts/episode_return" || column == "charts/discounted_return" ||
         column == "charts/episode_length" || column.rfind("losses/", 0) == 0;
}

// The task a run trained on (its config.json's "task"), or null.
nlohmann::json run_task(const fs::path& dir) {
  std::ifstream in(dir / "config.json");
  const nlohmann::json c = in ? nlohmann::json::parse(in, nullptr, false) : nlohmann::json();
  return c.is_object() && c.contains("task") ? c["task"] : nlohmann::json();
}

// The Bayes-optimal and random returns of one task: from a run's eval.json where it has them
// (the numbers its evaluation compared with), else from the task's own solver and a random
// agent over kReferenceEpisodes episodes. None, with a warning, when the runs' tasks differ.
std::vector<ReferenceLine> references(const std::vector<fs::path>& run_dirs) {
  const nlohmann::json task = run_task(run_dirs.front());
  for (const fs::path& dir : run_dirs)
    if (run_task(dir) != task) {
      spdlog::warn("plot: the runs trained on different tasks: the return chart has no Bayes or random line");
      return {};
    }
  for (const fs::path& dir : run_dirs) {
    std::ifstream in(dir / "eval.json");
    const nlohmann::json e = in ? nlohmann::json::parse(in, nullptr, false) : nlohmann::json();
    if (e.is_object() && e.value("checkpoint", "") == "final" && e.contains("bayes_return") &&
        e["bayes_return"].is_number() && e["random_return"].is_number())
      return {{"Bayes-optimal", e["bayes_return"].get<double>()}, {"random", e["random_return"].get<double>()}};
  }
  if (task.is_null()) return {};
  constexpr int64_t kReferenceEpisodes = 2000;
  const auto t = make_task(task);
  const References refs = compute_references(*t, kReferenceEpisodes, 1);
  std::vector<ReferenceLine> out;
  if (refs.has_bayes) out.push_back({"Bayes-optimal", refs.bayes.episode_return.mean()});
  out.push_back({"random", refs.random.episode_return.mean()});
  spdlog::info("plot: no run has an eval.json; reference lines from {}'s solver and a random agent ({} episodes)",
               t->spec().id, kReferenceEpisodes);
  return out;
}

std::string series_name(const fs::path& dir) {
  const fs::path clean = dir.lexically_normal();
  return (clean.has_filename() ? clean : clean.parent_path()).filename().string();
}

}  // namespace

std::vector<fs::path> plot_runs(const std::vector<fs::path>& run_dirs, const fs::path& out_dir) {
  if (run_dirs.empty()) throw Error("plot: no run given");
  std::vector<MetricsTable> tables;
  std::vector<std::string> metrics;  // in the first run's column order, then new ones
  for (const fs::path& dir : run_dirs) {
    if (!fs::exists(dir / "metrics.csv"))
      throw Error("plot: " + dir.string() + " has no metrics.csv (not a metarl run)");
    tables.push_back(read_metrics_csv(dir / "metrics.csv"));
    if (tables.back().index("env_steps") < 0)
      throw Error("plot: " + (dir / "metrics.csv").string() + " has no env_steps column");
    for (const std::string& c : tables.back().columns)
      if (plotted(c) && std::find(metrics.begin(), metrics.end(), c) == metrics.end()) metrics.push_back(c);
  }
  fs::create_directories(out_dir);
  std::vector<fs::path> written;
  for (const std::string& metric : metrics) {
    LineChart chart;
    chart.title = metric_label(metric) + (run_dirs.size() == 1 ? " — " + series_name(run_dirs[0]) : "");
    chart.x_label = "environment steps";
    chart.y_label = metric_label(metric);
    for (size_t k = 0; k < run_dirs.size(); ++k) {
      if (tables[k].index(metric) < 0) continue;
      // Colour by run, not by place in this chart: a run lacking a metric shifts no other's.
      chart.series.push_back({series_name(run_dirs[k]),
                              tables[k].column("env_steps"),
                              tables[k].column(metric),
                              {},
                              {},
                              static_cast<int>(k)});
    }
    if (metric == "charts/episode_return") chart.references = references(run_dirs);
    std::string file;
    for (char c : metric) file += std::isalnum(static_cast<unsigned char>(c)) ? c : '_';
    const auto files = write_picture_files(out_dir / (file + ".svg"), render_svg(chart));
    written.insert(written.end(), files.begin(), files.end());
  }
  return written;
}

namespace {
bool on_path(const std::string& program) {
  const char* path = std::getenv("PATH");
  std::stringstream dirs(path ? path : "");
  for (std::string d; std::getline(dirs, d, ':');)
    if (!d.empty() && ::access((fs::path(d) / program).c_str(), X_OK) == 0) return true;
  return false;
}
}  // namespace

bool svg_to_png(const fs::path& svg, const fs::path& png) {
  if (!on_path("rsvg-convert")) return false;
  const std::string tmp = png.string() + ".tmp", in = svg.string();
  std::vector<std::string> args = {"rsvg-convert", "--background-color", "white", "-o", tmp, in};
  std::vector<char*> argv;
  for (std::string& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  pid_t pid = 0;
  if (posix_spawnp(&pid, "rsvg-convert", nullptr, nullptr, argv.data(), environ) != 0)
    throw Error("cannot run rsvg-convert for " + in);
  int status = 0;
  waitpid(pid, &status, 0);
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) {
    fs::remove(tmp);
    throw Error("rsvg-convert failed on " + in);
  }
  fs::rename(tmp, png);
  return true;
}

std::vector<fs::path> write_picture_files(const fs::path& svg, const std::string& text) {
  write_file_atomic(svg, text);
  fs::path png = svg;
  png.replace_extension(".png");
  if (svg_to_png(svg, png)) return {svg, png};
  static std::once_flag said;
  std::call_once(said, [] {
    spdlog::warn(
        "rsvg-convert is not installed: pictures are written as SVG only (apt-get install librsvg2-bin "
        "for a PNG beside each)");
  });
  return {svg};
}

}  // namespace metarl
