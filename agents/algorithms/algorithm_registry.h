#pragma once
// The RL algorithms by name (train.algorithm): each one's own config keys ("<name>.*"), its
// checks of a run config, and how to build its update (algorithm.h). An algorithm lives in
// its own folder and is registered by one line in algorithms/algorithm_list.h; the config
// schema and train.algorithm's choices are read from here. No LibTorch in this header.
#include <memory>
#include <string>
#include <vector>

#include "core/config.h"

namespace metarl {

struct RunConfig;
struct TaskSpec;
class Algorithm;

struct AlgorithmEntry {
  std::string name;                 // train.algorithm
  std::string help;                 // what train.algorithm's help says of it
  std::vector<ConfigField> fields;  // its own keys
  // Throws Error naming the key where `config` breaks one of this algorithm's rules.
  // `selected`: it is the run's train.algorithm (a key of its own may constrain the others).
  void (*check)(const RunConfig& config, bool selected) = nullptr;
  std::unique_ptr<Algorithm> (*make)(const RunConfig& config, const TaskSpec& spec) = nullptr;
};

// In registration order.
const std::vector<AlgorithmEntry>& algorithms();
std::vector<std::string> algorithm_names();
// Throws Error naming the known algorithms.
const AlgorithmEntry& find_algorithm(const std::string& name);

}  // namespace metarl
