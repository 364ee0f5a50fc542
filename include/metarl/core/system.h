#pragma once
#include <string>

namespace metarl {
// Which BLAS provides libblas.so.3 in this process, for the start-up log line.
std::string loaded_blas();
}  // namespace metarl
