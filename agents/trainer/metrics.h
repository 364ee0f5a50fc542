#pragma once
// metrics.csv: one row per logging interval, CleanRL-style column names. The whole file is
// rewritten atomically at each row, so it is never half-written.
#include <filesystem>
#include <string>
#include <vector>

namespace metarl {

class MetricsWriter {
 public:
  MetricsWriter(std::filesystem::path path, std::vector<std::string> columns);
  void add_row(const std::vector<double>& values);
  const std::vector<std::string>& columns() const { return columns_; }

 private:
  std::filesystem::path path_;
  std::vector<std::string> columns_;
  std::string text_;
};

}  // namespace metarl
