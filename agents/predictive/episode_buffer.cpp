#include "predictive/episode_buffer.h"

#include <algorithm>

#include "metarl/core/error.h"

namespace metarl {

EpisodeBuffer::EpisodeBuffer(int capacity, int horizon, int input_dim)
    : capacity_(capacity), horizon_(horizon), input_dim_(input_dim), lengths_(static_cast<size_t>(capacity), 0) {
  if (capacity < 1) throw Error("episode buffer: capacity must be at least 1");
  inputs_ = torch::zeros({capacity, horizon + 1, input_dim});
}

void EpisodeBuffer::add(const torch::Tensor& inputs, const std::vector<int>& lengths) {
  const int64_t steps = inputs.size(0);
  const int n = static_cast<int>(inputs.size(1));
  const torch::Tensor batch_major = inputs.transpose(0, 1);  // [N, T' + 1, D]
  for (int i = 0; i < n; ++i) {
    torch::Tensor slot = inputs_[next_];
    slot.zero_();
    slot.narrow(0, 0, steps).copy_(batch_major[i]);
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
  const torch::Tensor index = torch::tensor(picked, torch::kInt64);
  out.inputs = inputs_.index_select(0, index).narrow(1, 0, longest + 1).transpose(0, 1).contiguous();
  out.mask = torch::zeros({longest, b});
  float* m = out.mask.data_ptr<float>();
  for (int j = 0; j < b; ++j)
    for (int t = 0; t < lengths_[static_cast<size_t>(picked[static_cast<size_t>(j)])]; ++t) m[t * b + j] = 1.0F;
  return out;
}

}  // namespace metarl
