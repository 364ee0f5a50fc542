#include "agents/algorithms/algorithm_registry.h"

#include "core/error.h"

namespace metarl {

#define METARL_ALGORITHM(f) AlgorithmEntry f();
#include "agents/algorithms/algorithm_list.h"
#undef METARL_ALGORITHM

const std::vector<AlgorithmEntry>& algorithms() {
  static const std::vector<AlgorithmEntry> list = {
#define METARL_ALGORITHM(f) f(),
#include "agents/algorithms/algorithm_list.h"
#undef METARL_ALGORITHM
  };
  return list;
}

std::vector<std::string> algorithm_names() {
  std::vector<std::string> names;
  for (const AlgorithmEntry& a : algorithms()) names.push_back(a.name);
  return names;
}

const AlgorithmEntry& find_algorithm(const std::string& name) {
  for (const AlgorithmEntry& a : algorithms())
    if (a.name == name) return a;
  std::string known;
  for (const std::string& n : algorithm_names()) known += (known.empty() ? "" : ", ") + n;
  throw Error("unknown algorithm '" + name + "' (known: " + known + ")");
}

}  // namespace metarl
