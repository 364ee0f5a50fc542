#pragma once
// A group of parameters packed into one contiguous buffer, and their gradients into another:
// each parameter (and its .grad()) becomes a view into the buffers, so the optimizer step and
// the gradient-norm clipping are a few ops over one tensor instead of a few per parameter
// (at 64 units they were ~20% of an update, almost all per-op overhead). The arithmetic is
// the same, element by element.
#include <torch/torch.h>

#include <vector>

namespace metarl {

class FlatParameters {
 public:
  explicit FlatParameters(std::vector<torch::Tensor> params);
  // What the optimizer and clipping see: one tensor whose .grad() is the flat gradient.
  const torch::Tensor& tensor() const { return flat_; }
  std::vector<torch::Tensor> as_list() const { return {flat_}; }
  int64_t numel() const { return flat_.numel(); }
  // After torch::load has replaced the parameters' storage (it does), make them views again,
  // keeping their loaded values.
  void repack();

 private:
  std::vector<torch::Tensor> params_;
  torch::Tensor flat_, flat_grad_;
};

}  // namespace metarl
