#include "trainer/metrics.h"

#include <cstdio>

#include "metarl/core/error.h"
#include "metarl/core/files.h"

namespace metarl {

MetricsWriter::MetricsWriter(std::filesystem::path path, std::vector<std::string> columns)
    : path_(std::move(path)), columns_(std::move(columns)) {
  for (size_t i = 0; i < columns_.size(); ++i) text_ += (i ? "," : "") + columns_[i];
  text_ += "\n";
  write_file_atomic(path_, text_);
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
