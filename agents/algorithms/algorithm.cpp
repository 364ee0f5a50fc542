#include "agents/algorithms/algorithm.h"

#include "core/error.h"

namespace metarl {

std::unique_ptr<Algorithm> make_algorithm(const RunConfig& config, const TaskSpec& spec) {
  const AlgorithmEntry* entry = nullptr;
  try {
    entry = &find_algorithm(config.algorithm);
  } catch (const Error& e) {
    throw Error(config.source + ": key 'train.algorithm': " + e.what());
  }
  return entry->make(config, spec);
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
