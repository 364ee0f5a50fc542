#include "agents/trainer/metrics.h"

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <sstream>

#include "core/error.h"
#include "core/files.h"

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

namespace {

// The numbers of one metrics row; empty if a field is not a number or the count is wrong.
std::vector<double> parse_row(const std::string& line, size_t columns) {
  std::vector<double> values;
  const char* p = line.c_str();
  for (size_t k = 0; k < columns; ++k) {
    char* end = nullptr;
    values.push_back(std::strtod(p, &end));
    if (end == p || (*end != ',' && *end != '\0') || (*end == '\0') != (k + 1 == columns)) return {};
    p = *end == ',' ? end + 1 : end;
  }
  return values;
}

}  // namespace

MetricsWriter MetricsWriter::resume(std::filesystem::path path, std::vector<std::string> columns, int64_t up_to_update,
                                    int64_t log_interval, int64_t* dropped) {
  MetricsWriter w;
  w.path_ = std::move(path);
  w.columns_ = std::move(columns);
  const std::string where = "metrics file " + w.path_.string();
  std::string header;
  for (size_t i = 0; i < w.columns_.size(); ++i) header += (i ? "," : "") + w.columns_[i];
  const std::string text = read_file(w.path_, "metrics file");
  std::istringstream lines(text);
  std::string line;
  if (!std::getline(lines, line) || line != header)
    throw Error(where + ": its header is not this run's columns; cannot resume");
  w.text_ = header + "\n";
  int64_t expected = log_interval, kept_last = 0, number = 1;
  *dropped = 0;
  while (std::getline(lines, line)) {
    ++number;
    if (line.empty()) continue;
    const std::vector<double> row = parse_row(line, w.columns_.size());
    if (!row.empty() && row[0] > static_cast<double>(up_to_update)) {
      ++*dropped;  // written after the checkpoint: trained again
      continue;
    }
    if (row.empty() || row[0] != std::floor(row[0]) || row[0] <= static_cast<double>(kept_last))
      throw Error(where + ": line " + std::to_string(number) + " is damaged (expected " +
                  std::to_string(w.columns_.size()) + " numbers, the update after " + std::to_string(kept_last) +
                  " first); the rows cannot be resumed: restore the file from a copy, or train the run again");
    const auto update = static_cast<int64_t>(row[0]);
    if (update > expected)
      throw Error(where + ": holds no row for update " + std::to_string(expected) + " (one every " +
                  std::to_string(log_interval) + " updates up to the checkpoint's " + std::to_string(up_to_update) +
                  "); those rows were lost: restore the file from a copy, or train the run again");
    if (update == expected) expected += log_interval;
    kept_last = update;
    w.text_ += line + "\n";
  }
  if (expected <= up_to_update)
    throw Error(where + ": holds no row for update " + std::to_string(expected) + " (one every " +
                std::to_string(log_interval) + " updates up to the checkpoint's " + std::to_string(up_to_update) +
                "); those rows were lost: restore the file from a copy, or train the run again");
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
