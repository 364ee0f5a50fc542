#pragma once
// metrics.csv: one row per logging interval, CleanRL-style column names. The whole file is
// rewritten atomically at each row, so it is never half-written.
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "core/stats.h"

namespace metarl {

// The metrics of one logging interval, by name: each column is declared once, by the part that
// computes it (trainer, algorithm, agent kind), in the order it appears in metrics.csv.
// A mean column averages what was added since the last row; a value column shows the last
// value set. The means are what a checkpoint saves, in declaration order.
class IntervalMetrics {
 public:
  void declare_mean(const std::string& name) { declare(name, true); }
  void declare_value(const std::string& name) { declare(name, false); }
  void add(const std::string& name, double x) { stats(name).add(x); }
  void set(const std::string& name, double x) { column(name, false).value = x; }
  RunningStats& stats(const std::string& name) { return column(name, true).stats; }
  double mean(const std::string& name) { return stats(name).mean(); }
  std::vector<std::string> names() const;
  std::vector<double> row() const;  // one value per column: the means, and the values set
  void reset_means();
  std::vector<RunningStats> saved_means() const;
  // Restores saved_means(). Also accepts a checkpoint written before the metrics had names,
  // which saved all 13 accumulators of both kinds: the ones this run does not declare must
  // then be empty. Returns false when `saved` fits neither.
  bool restore_means(const std::vector<RunningStats>& saved);

 private:
  struct Column {
    std::string name;
    bool is_mean = true;
    RunningStats stats;
    double value = 0;
  };
  void declare(const std::string& name, bool is_mean);
  Column& column(const std::string& name, bool is_mean);
  std::vector<Column> columns_;
};

class MetricsWriter {
 public:
  MetricsWriter(std::filesystem::path path, std::vector<std::string> columns);
  // A resumed run's writer: keeps the rows of `path` up to update `up_to_update` (a later
  // row was written after the checkpoint the run resumes from) and drops the rest, counting
  // them in *dropped. Throws, naming the file and the row, if the header is not `columns`, a
  // kept row is damaged (not a number per column), or a row every `log_interval` updates up
  // to the checkpoint is missing: those rows were lost and resuming would not bring them back.
  static MetricsWriter resume(std::filesystem::path path, std::vector<std::string> columns, int64_t up_to_update,
                              int64_t log_interval, int64_t* dropped);
  void add_row(const std::vector<double>& values);
  const std::vector<std::string>& columns() const { return columns_; }

 private:
  MetricsWriter() = default;
  std::filesystem::path path_;
  std::vector<std::string> columns_;
  std::string text_;
};

}  // namespace metarl
