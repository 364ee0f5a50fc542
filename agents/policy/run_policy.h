#pragma once
// A trained run's policy behind an interface without LibTorch types, for callers that step it
// themselves (the Python module): a batch of envs, each fed its network input
// x_t = (o_t, a_{t-1} encoding, r_{t-1}) (method §3.1) step by step, with the recurrent state
// carried inside. Each step is the acting step `metarl eval` runs (policy/acting_step.h).
#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "envs/common/env.h"

namespace metarl {

class RunPolicy {
 public:
  // Loads run_dir's checkpoint `which` (untrained | final | update_N | PATH); actions are
  // sampled from the stream stream_seed(seed, "python_actions", 0).
  RunPolicy(const std::filesystem::path& run_dir, const std::string& which, uint64_t seed);
  ~RunPolicy();
  RunPolicy(RunPolicy&&) noexcept;
  RunPolicy& operator=(RunPolicy&&) noexcept;

  const TaskSpec& spec() const;  // the run's task
  const std::string& kind() const;
  const std::filesystem::path& checkpoint() const;
  int64_t update() const;  // the update the checkpoint was written at
  bool continuous() const;
  int input_dim() const;
  int output_dim() const;              // discrete: actions (logits); continuous: action dimension (means)
  int hidden_size() const;             // the carried state's width: the recurrent units (an LSTM: 2 x, h and c)
  std::vector<float> log_std() const;  // Gaussian policy: [output_dim]; discrete: empty

  // Starts `batch` episodes: every recurrent state becomes the agent's initial state.
  void reset(int batch);
  int batch() const;
  // inputs [batch, input_dim] row-major -> outputs [batch, output_dim]; advances the states.
  const std::vector<float>& step(const float* inputs);
  // Actions from the last step's outputs, one per env: indices (discrete) or [batch, dim]
  // values (continuous) written into `indices` / `values`.
  void sample(bool greedy, int* indices, float* values);
  // The recurrent states [batch, hidden_size], row-major.
  const std::vector<float>& state() const;
  void set_state(const float* state);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace metarl
