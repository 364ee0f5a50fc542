#pragma once
// Single Linear layers of the update as autograd nodes with their own backward (raw buffers,
// BLAS products): a Linear layer under autograd is an addmm forward and a transpose, two mm
// and a sum backward, each with its dispatch and allocation, which at the experiments' sizes
// cost more than the products. `linear_rows_node` is one layer; `embedding_rows_node` the
// per-stream input embedding (InputEmbedding: each stream of x_t through its own Linear and
// a ReLU, concatenated) as one node.
#include <torch/torch.h>

#include <vector>

namespace metarl {

// x [K, in] W^T + b for W [out, in] (torch's layout).
torch::Tensor linear_rows_node(const torch::Tensor& x, const torch::Tensor& w, const torch::Tensor& b);

// One stream of an embedding: x[:, offset, offset + width) through (w [E, width], b [E]).
struct EmbeddingStream {
  int64_t offset, width;
  torch::Tensor w, b;
};
// [K, D] -> [K, streams x E]: relu(x_s W_s^T + b_s) side by side. No gradient reaches x.
torch::Tensor embedding_rows_node(const torch::Tensor& x, const std::vector<EmbeddingStream>& streams);

}  // namespace metarl
