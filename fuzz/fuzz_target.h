#pragma once
// What every fuzz target shares: the input as text, and the rule that bad input may only
// ever end in a metarl::Error. Any other exception is a finding: the target aborts, so
// libFuzzer (and the ctest replay) report it with its input.
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <string>

#include "core/error.h"

namespace metarl::fuzz {

template <typename F>
int only_clear_errors(F&& body) {
  try {
    body();
  } catch (const Error&) {
    // the expected outcome for bad input
  } catch (const std::exception& e) {
    std::fprintf(stderr, "finding: an exception other than metarl::Error: %s\n", e.what());
    std::abort();
  }
  return 0;
}

inline std::string text_of(const uint8_t* data, size_t size) { return {reinterpret_cast<const char*>(data), size}; }

}  // namespace metarl::fuzz
