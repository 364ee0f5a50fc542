#pragma once
// metrics.csv: one row per logging interval, CleanRL-style column names. The whole file is
// rewritten atomically at each row, so it is never half-written.
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

namespace metarl {

class MetricsWriter {
 public:
  MetricsWriter(std::filesystem::path path, std::vector<std::string> columns);
  // A resumed run's writer: keeps the rows of `path` up to update `up_to_update` (a later
  // row was written after the checkpoint the run resumes from) and drops the rest. Throws if
  // the file is missing or its header is not `columns`.
  static MetricsWriter resume(std::filesystem::path path, std::vector<std::string> columns, int64_t up_to_update);
  void add_row(const std::vector<double>& values);
  const std::vector<std::string>& columns() const { return columns_; }

 private:
  MetricsWriter() = default;
  std::filesystem::path path_;
  std::vector<std::string> columns_;
  std::string text_;
};

}  // namespace metarl
