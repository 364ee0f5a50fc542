#pragma once
// One exception type for every user-facing error (bad config, bad task name, missing file,
// corrupt checkpoint). `main` catches it once, prints its message and exits with code 2;
// anything else is an internal error (exit 1).
#include <stdexcept>
#include <string>

namespace metarl {

class Error : public std::runtime_error {
 public:
  explicit Error(const std::string& message) : std::runtime_error(message) {}
};

}  // namespace metarl
