#pragma once
// A ring buffer of recent whole episodes for the VAE (method §3.3): the network inputs
// x_0..x_len of each episode (they hold every action, reward and observation), padded to
// the horizon, and the episode lengths.
#include <torch/torch.h>

#include <vector>

#include "core/rng.h"

namespace metarl {

struct EpisodeBatch {
  torch::Tensor inputs;  // [T + 1, B, D], time-major
  torch::Tensor mask;    // [T, B]: 1 on valid steps
};

class EpisodeBuffer {
 public:
  EpisodeBuffer(int capacity, int horizon, int input_dim);
  // inputs [T' + 1, N, D] time-major (T' <= horizon), lengths[i] valid steps of episode i.
  void add(const torch::Tensor& inputs, const std::vector<int>& lengths);
  // `batch` distinct episodes (all of them if fewer are stored), drawn uniformly; time
  // trimmed to the longest episode drawn.
  EpisodeBatch sample(int batch, Rng& rng) const;
  int size() const { return size_; }
  // Everything the buffer holds, for checkpoints (a resumed run samples the same batches).
  struct State {
    torch::Tensor inputs;   // [capacity, horizon + 1, D]
    torch::Tensor lengths;  // [capacity] int64
    int64_t size = 0, next = 0;
  };
  State state() const;
  // Throws if the state was written for another capacity, horizon or input width.
  void restore(const State& state);
  int capacity() const { return capacity_; }

 private:
  int capacity_, horizon_, input_dim_;
  int size_ = 0, next_ = 0;
  torch::Tensor inputs_;  // [capacity, horizon + 1, D]
  std::vector<int> lengths_;
};

}  // namespace metarl
