#include "agents/algorithms/algorithm_registry.h"

#include "core/named_entries.h"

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

std::vector<std::string> algorithm_names() { return entry_names(algorithms()); }

const AlgorithmEntry& find_algorithm(const std::string& name) { return find_entry(algorithms(), name, "algorithm"); }

}  // namespace metarl
