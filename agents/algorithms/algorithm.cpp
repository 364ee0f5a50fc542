#include "agents/algorithms/algorithm.h"

#include "core/error.h"

namespace metarl {

#define METARL_ALGORITHM(name, f) std::unique_ptr<Algorithm> f(const RunConfig&, const TaskSpec&);
#include "agents/algorithms/algorithm_list.h"
#undef METARL_ALGORITHM

const std::vector<AlgorithmEntry>& algorithms() {
  static const std::vector<AlgorithmEntry> list = {
#define METARL_ALGORITHM(name, f) {#name, f},
#include "agents/algorithms/algorithm_list.h"
#undef METARL_ALGORITHM
  };
  return list;
}

std::unique_ptr<Algorithm> make_algorithm(const RunConfig& config, const TaskSpec& spec) {
  for (const AlgorithmEntry& a : algorithms())
    if (a.name == config.algorithm) return a.make(config, spec);
  throw Error(config.source + ": key 'train.algorithm': unknown algorithm '" + config.algorithm + "'");
}

PackedRollout::PackedRollout(const Rollout& rollout) : packed(pack_episodes(rollout.lengths)) {
  batch.episode_inputs = rollout.inputs.narrow(0, 0, rollout.steps + 1);
  batch.lengths = &rollout.lengths;
  batch.packed = &packed;
  batch.packed_inputs = packed.gather(batch.episode_inputs);
  batch.steps = rollout.steps;
  batch.num_envs = static_cast<int>(rollout.lengths.size());
}

double entropy_coef_at(const RunConfig& config, double progress) {
  return config.annealed(config.entropy_coef, config.entropy_coef_final, progress);
}

}  // namespace metarl
