#include "plot/run_plots.h"

#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cstdlib>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "metarl/core/error.h"
#include "metarl/core/files.h"
#include "plot/svg_charts.h"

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

// Bayes-optimal and random returns, if every run's eval.json has them for one task.
std::vector<ReferenceLine> references(const std::vector<fs::path>& run_dirs) {
  std::string task;
  double bayes = 0, random = 0;
  for (const fs::path& dir : run_dirs) {
    std::ifstream in(dir / "eval.json");
    if (!in) return {};
    const nlohmann::json e = nlohmann::json::parse(in, nullptr, false);
    if (e.is_discarded() || !e.contains("bayes_return") || !e["bayes_return"].is_number()) return {};
    if (!task.empty() && e.value("task_id", "") != task) return {};
    task = e.value("task_id", "");
    bayes = e["bayes_return"].get<double>(), random = e["random_return"].get<double>();
  }
  return {{"Bayes-optimal", bayes}, {"random", random}};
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
      chart.series.push_back(
          {series_name(run_dirs[k]), tables[k].column("env_steps"), tables[k].column(metric), {}, {}});
    }
    if (metric == "charts/episode_return") chart.references = references(run_dirs);
    std::string file;
    for (char c : metric) file += std::isalnum(static_cast<unsigned char>(c)) ? c : '_';
    const fs::path svg = out_dir / (file + ".svg");
    write_file_atomic(svg, render_svg(chart));
    written.push_back(svg);
    const fs::path png = out_dir / (file + ".png");
    if (svg_to_png(svg, png)) written.push_back(png);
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

}  // namespace metarl
