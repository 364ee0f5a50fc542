#pragma once
// Lookups in a registry of entries that each have a `name` (agent kinds, RL algorithms).
#include <string>
#include <vector>

#include "core/error.h"

namespace metarl {

template <typename Entry>
std::vector<std::string> entry_names(const std::vector<Entry>& entries) {
  std::vector<std::string> names;
  for (const Entry& e : entries) names.push_back(e.name);
  return names;
}

// The entry called `name`; throws Error "unknown <what> 'name' (known: a, b)".
template <typename Entry>
const Entry& find_entry(const std::vector<Entry>& entries, const std::string& name, const std::string& what) {
  for (const Entry& e : entries)
    if (e.name == name) return e;
  std::string known;
  for (const std::string& n : entry_names(entries)) known += (known.empty() ? "" : ", ") + n;
  throw Error("unknown " + what + " '" + name + "' (known: " + known + ")");
}

}  // namespace metarl
