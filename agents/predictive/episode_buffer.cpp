#include "agents/predictive/episode_buffer.h"

#include <algorithm>

#include "core/error.h"

namespace metarl {

EpisodeBuffer::EpisodeBuffer(int capacity, int horizon, int input_dim)
    : capacity_(capacity), horizon_(horizon), input_dim_(input_dim), lengths_(static_cast<size_t>(capacity), 0) {
  if (capacity < 1) throw Error("episode buffer: capacity must be at least 1");
  inputs_ = torch::zeros({capacity, horizon + 1, input_dim});
}

void EpisodeBuffer::add(const torch::Tensor& inputs, const std::vector<int>& lengths) {
  const torch::Tensor x = inputs.contiguous();  // [T' + 1, N, D], time-major
  const int64_t steps = x.size(0), n = x.size(1), D = input_dim_, slot_rows = horizon_ + 1;
  if (x.size(2) != D || steps > slot_rows) throw Error("episode buffer: episodes wider or longer than its slots");
  const float* from = x.data_ptr<float>();
  float* slots = inputs_.data_ptr<float>();
  // Row copies, not a few tensor ops per episode: this runs every update.
  for (int64_t i = 0; i < n; ++i) {
    float* slot = slots + static_cast<int64_t>(next_) * slot_rows * D;
    for (int64_t t = 0; t < steps; ++t) std::copy_n(from + (t * n + i) * D, D, slot + t * D);
    std::fill(slot + steps * D, slot + slot_rows * D, 0.0F);
    lengths_[static_cast<size_t>(next_)] = lengths[static_cast<size_t>(i)];
    next_ = (next_ + 1) % capacity_;
    size_ = std::min(size_ + 1, capacity_);
  }
}

EpisodeBuffer::State EpisodeBuffer::state() const {
  State s;
  s.inputs = inputs_.clone();
  s.lengths = torch::tensor(std::vector<int64_t>(lengths_.begin(), lengths_.end()), torch::kInt64);
  s.size = size_;
  s.next = next_;
  return s;
}

void EpisodeBuffer::restore(const State& s) {
  if (!s.inputs.defined() || s.inputs.sizes() != inputs_.sizes() || s.lengths.numel() != capacity_ || s.size < 0 ||
      s.size > capacity_ || s.next < 0 || s.next >= capacity_)
    throw Error("episode buffer: the saved buffer has another capacity, horizon or input width than this run's");
  inputs_.copy_(s.inputs);
  const torch::Tensor lengths = s.lengths.to(torch::kInt64).contiguous();
  for (int k = 0; k < capacity_; ++k)
    lengths_[static_cast<size_t>(k)] = static_cast<int>(lengths.data_ptr<int64_t>()[k]);
  size_ = static_cast<int>(s.size);
  next_ = static_cast<int>(s.next);
}

EpisodeBatch EpisodeBuffer::sample(int batch, Rng& rng) const {
  if (size_ == 0) throw Error("episode buffer: sample from an empty buffer");
  const int b = std::min(batch, size_);
  std::vector<int64_t> picked;
  picked.reserve(static_cast<size_t>(b));
  if (b == size_) {
    for (int k = 0; k < size_; ++k) picked.push_back(k);
  } else {
    while (static_cast<int>(picked.size()) < b) {  // b << size in practice: rejection is cheap
      const auto k = static_cast<int64_t>(rng.below(static_cast<uint64_t>(size_)));
      if (std::find(picked.begin(), picked.end(), k) == picked.end()) picked.push_back(k);
    }
  }
  int longest = 0;
  for (int64_t k : picked) longest = std::max(longest, lengths_[static_cast<size_t>(k)]);
  EpisodeBatch out;
  const int64_t D = input_dim_, slot_rows = horizon_ + 1;
  out.inputs = torch::empty({longest + 1, b, D});  // time-major, as the rollout's
  const float* slots = inputs_.data_ptr<float>();
  float* to = out.inputs.data_ptr<float>();
  for (int j = 0; j < b; ++j)
    for (int t = 0; t <= longest; ++t)
      std::copy_n(slots + (picked[static_cast<size_t>(j)] * slot_rows + t) * D, D, to + (t * b + j) * D);
  out.mask = torch::zeros({longest, b});
  float* m = out.mask.data_ptr<float>();
  for (int j = 0; j < b; ++j)
    for (int t = 0; t < lengths_[static_cast<size_t>(picked[static_cast<size_t>(j)])]; ++t) m[t * b + j] = 1.0F;
  return out;
}

}  // namespace metarl
