#include "trainer/metrics.h"

#include <cstdio>
#include <cstdlib>
#include <sstream>

#include "metarl/core/error.h"
#include "metarl/core/files.h"

namespace metarl {

void IntervalMetrics::declare(const std::string& name, bool is_mean) {
  for (const Column& c : columns_)
    if (c.name == name) throw std::logic_error("IntervalMetrics: column " + name + " declared twice");
  columns_.push_back({name, is_mean, {}, 0});
}

IntervalMetrics::Column& IntervalMetrics::column(const std::string& name, bool is_mean) {
  for (Column& c : columns_)
    if (c.name == name) {
      if (c.is_mean != is_mean) throw std::logic_error("IntervalMetrics: column " + name + " used as the other kind");
      return c;
    }
  throw std::logic_error("IntervalMetrics: column " + name + " was never declared");
}

std::vector<std::string> IntervalMetrics::names() const {
  std::vector<std::string> out;
  for (const Column& c : columns_) out.push_back(c.name);
  return out;
}

std::vector<double> IntervalMetrics::row() const {
  std::vector<double> out;
  for (const Column& c : columns_) out.push_back(c.is_mean ? c.stats.mean() : c.value);
  return out;
}

void IntervalMetrics::reset_means() {
  for (Column& c : columns_) c.stats = RunningStats();
}

std::vector<RunningStats> IntervalMetrics::saved_means() const {
  std::vector<RunningStats> out;
  for (const Column& c : columns_)
    if (c.is_mean) out.push_back(c.stats);
  return out;
}

bool IntervalMetrics::restore_means(const std::vector<RunningStats>& saved) {
  constexpr size_t kBeforeNames = 13;  // ep_return ... l_grad, then the VAE's five, for every kind
  size_t means = 0;
  for (const Column& c : columns_) means += c.is_mean ? 1 : 0;
  if (saved.size() != means) {
    if (saved.size() != kBeforeNames || means > kBeforeNames) return false;
    for (size_t i = means; i < saved.size(); ++i)
      if (saved[i].count() != 0) return false;
  }
  size_t i = 0;
  for (Column& c : columns_)
    if (c.is_mean) c.stats = saved[i++];
  return true;
}

MetricsWriter::MetricsWriter(std::filesystem::path path, std::vector<std::string> columns)
    : path_(std::move(path)), columns_(std::move(columns)) {
  for (size_t i = 0; i < columns_.size(); ++i) text_ += (i ? "," : "") + columns_[i];
  text_ += "\n";
  write_file_atomic(path_, text_);
}

MetricsWriter MetricsWriter::resume(std::filesystem::path path, std::vector<std::string> columns,
                                    int64_t up_to_update) {
  MetricsWriter w;
  w.path_ = std::move(path);
  w.columns_ = std::move(columns);
  std::string header;
  for (size_t i = 0; i < w.columns_.size(); ++i) header += (i ? "," : "") + w.columns_[i];
  const std::string text = read_file(w.path_, "metrics file");
  std::istringstream lines(text);
  std::string line;
  if (!std::getline(lines, line) || line != header)
    throw Error("metrics file " + w.path_.string() + ": its header is not this run's columns; cannot resume");
  w.text_ = header + "\n";
  while (std::getline(lines, line)) {
    if (line.empty()) continue;
    char* end = nullptr;
    const double update = std::strtod(line.c_str(), &end);
    if (end == line.c_str()) throw Error("metrics file " + w.path_.string() + ": a row without an update number");
    if (update > static_cast<double>(up_to_update)) break;
    w.text_ += line + "\n";
  }
  write_file_atomic(w.path_, w.text_);
  return w;
}

void MetricsWriter::add_row(const std::vector<double>& values) {
  if (values.size() != columns_.size()) throw std::logic_error("MetricsWriter: wrong number of values");
  char buf[64];
  for (size_t i = 0; i < values.size(); ++i) {
    // %.17g round-trips doubles exactly, so identical runs give identical files.
    std::snprintf(buf, sizeof buf, "%.17g", values[i]);
    text_ += (i ? "," : "") + std::string(buf);
  }
  text_ += "\n";
  write_file_atomic(path_, text_);
}

}  // namespace metarl
