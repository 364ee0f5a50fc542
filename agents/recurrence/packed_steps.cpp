#include "agents/recurrence/packed_steps.h"

#include <algorithm>
#include <numeric>

#include "core/error.h"

namespace metarl {

PackedSteps pack_episodes(const std::vector<int>& lengths) {
  PackedSteps p;
  p.num_envs = static_cast<int64_t>(lengths.size());
  p.order.resize(lengths.size());
  std::iota(p.order.begin(), p.order.end(), 0);
  std::stable_sort(p.order.begin(), p.order.end(), [&](int64_t a, int64_t b) { return lengths[a] > lengths[b]; });
  const int T = lengths.empty() ? 0 : lengths[p.order.front()];
  std::vector<int64_t> index;
  for (int t = 0; t < T; ++t) {
    p.offsets.push_back(static_cast<int64_t>(index.size()));
    for (int64_t env : p.order) {
      if (lengths[env] <= t) break;
      index.push_back(t * p.num_envs + env);
    }
    p.batch_sizes.push_back(static_cast<int64_t>(index.size()) - p.offsets.back());
  }
  p.index = torch::tensor(index, torch::kInt64);
  return p;
}

PackedSteps pack_episodes(const torch::Tensor& mask) {
  const torch::Tensor m = mask.to(torch::kFloat).contiguous();
  const int64_t T = m.size(0), N = m.size(1);
  const float* v = m.data_ptr<float>();
  std::vector<int> lengths(N, 0);
  for (int64_t i = 0; i < N; ++i) {
    while (lengths[i] < T && v[lengths[i] * N + i] != 0) ++lengths[i];
    for (int64_t t = lengths[i]; t < T; ++t)
      if (v[t * N + i] != 0) throw Error("pack_episodes: the mask's valid steps must be a prefix of each episode");
  }
  return pack_episodes(lengths);
}

torch::Tensor PackedSteps::gather(const torch::Tensor& padded, int64_t shift) const {
  if (padded.size(1) != num_envs || padded.size(0) < steps() + shift)
    throw Error("PackedSteps::gather: the padded tensor does not cover the packed steps");
  const torch::Tensor flat = padded.flatten(0, 1);
  if (flat.scalar_type() != torch::kFloat || !flat.is_contiguous() || flat.requires_grad())
    return flat.index_select(0, shift == 0 ? index : index + shift * num_envs);
  // Float rows (inputs, states, noise: several per update) by row copies, without the
  // index arithmetic and dispatch of index_select.
  const int64_t width = flat.numel() / std::max<int64_t>(1, flat.size(0));
  std::vector<int64_t> shape = flat.sizes().vec();
  shape[0] = rows();
  torch::Tensor out = torch::empty(shape, flat.options());
  const float* from = flat.data_ptr<float>();
  float* to = out.data_ptr<float>();
  const int64_t* idx = index.data_ptr<int64_t>();
  for (int64_t k = 0; k < rows(); ++k) std::copy_n(from + (idx[k] + shift * num_envs) * width, width, to + k * width);
  return out;
}

torch::Tensor PackedSteps::scatter(const torch::Tensor& packed, double fill) const {
  std::vector<int64_t> shape = {steps() * num_envs};
  for (int64_t d = 1; d < packed.dim(); ++d) shape.push_back(packed.size(d));
  torch::Tensor flat = torch::full(shape, fill, packed.options());
  flat = flat.index_copy(0, index, packed);
  shape[0] = num_envs;
  shape.insert(shape.begin(), steps());
  return flat.view(shape);
}

torch::Tensor PackedSteps::previous_rows() const {
  std::vector<int64_t> prev;
  for (int64_t t = 1; t < steps(); ++t)
    for (int64_t r = 0; r < batch_sizes[t]; ++r) prev.push_back(offsets[t - 1] + r);
  return torch::tensor(prev, torch::kInt64);
}

}  // namespace metarl
