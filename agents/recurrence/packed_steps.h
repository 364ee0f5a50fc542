#pragma once
// Whole episodes of different lengths, packed time-major without padding: the envs sorted by
// episode length (longest first, ties in env order), then for each step t the n_t envs still
// in their episode, rows [offset_t, offset_t + n_t). The envs live at step t are then a prefix
// of those live at t - 1, so one step's recurrent rows continue the previous step's first n_t.
#include <torch/torch.h>

#include <cstdint>
#include <vector>

namespace metarl {

struct PackedSteps {
  int64_t num_envs = 0;              // N: the padded layout's width
  std::vector<int64_t> batch_sizes;  // n_t for t in [0, T); non-increasing
  std::vector<int64_t> offsets;      // first packed row of step t
  std::vector<int64_t> order;        // env of rank r (longest episode first)
  torch::Tensor index;               // [K] int64: t * N + env of each packed row
  int64_t rows() const { return offsets.empty() ? 0 : offsets.back() + batch_sizes.back(); }
  int64_t steps() const { return static_cast<int64_t>(batch_sizes.size()); }
  // Packed rows of a padded time-major tensor [T', N, ...] (T' >= T + shift): the row of
  // (t + shift, env) for each packed (t, env). shift = 1 gives x_{t+1}.
  torch::Tensor gather(const torch::Tensor& padded, int64_t shift = 0) const;
  // The inverse: a padded [T, N, ...] tensor holding `packed` [K, ...] and `fill` elsewhere.
  torch::Tensor scatter(const torch::Tensor& packed, double fill = 0.0) const;
  // For rows of steps t >= 1, the packed row of the same env at t - 1 ([K - n_0] int64).
  torch::Tensor previous_rows() const;
};

// lengths[i] >= 0 steps of env i's episode, N = lengths.size().
PackedSteps pack_episodes(const std::vector<int>& lengths);
// The same from a mask [T, N] whose ones are a prefix of each column (the valid steps).
PackedSteps pack_episodes(const torch::Tensor& mask);

}  // namespace metarl
