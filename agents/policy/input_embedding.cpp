#include "agents/policy/input_embedding.h"

#include "agents/policy/linear_kernel.h"
#include "core/error.h"

namespace metarl {

InputEmbeddingImpl::InputEmbeddingImpl(int obs_dim, int action_width, int embed_dim, int reward_width)
    : embed_dim_(embed_dim) {
  if (embed_dim < 1) throw Error("input embedding: width must be at least 1");
  const struct {
    const char* name;
    int width;
  } streams[] = {{"observation", obs_dim}, {"action", action_width}, {"reward", reward_width}};
  int offset = 0;
  for (const auto& s : streams) {
    if (s.width > 0) {
      offsets_.push_back(offset);
      widths_.push_back(s.width);
      layers_.push_back(register_module(s.name, torch::nn::Linear(s.width, embed_dim)));
    }
    offset += s.width;
  }
}

torch::Tensor InputEmbeddingImpl::forward(const torch::Tensor& inputs) {
  if (inputs.dim() == 2 && !inputs.requires_grad()) {  // the update's packed rows: one node
    std::vector<EmbeddingStream> streams;
    for (size_t k = 0; k < layers_.size(); ++k)
      streams.push_back({offsets_[k], widths_[k], layers_[k]->weight, layers_[k]->bias});
    return embedding_rows_node(inputs, streams);
  }
  std::vector<torch::Tensor> parts;
  parts.reserve(layers_.size());
  for (size_t k = 0; k < layers_.size(); ++k)
    parts.push_back(torch::relu(layers_[k]->forward(inputs.narrow(-1, offsets_[k], widths_[k]))));
  return torch::cat(parts, -1);
}

torch::Tensor recurrent_input(const RewardOneHot& onehot, InputEmbedding& embedding, const torch::Tensor& inputs) {
  const torch::Tensor x = onehot.enabled() ? onehot.encode(inputs) : inputs;
  return embedding ? embedding->forward(x) : x;
}

std::vector<EmbeddingWeights> InputEmbeddingImpl::acting_weights() const {
  std::vector<EmbeddingWeights> out;
  for (size_t k = 0; k < layers_.size(); ++k)
    out.push_back({offsets_[k], widths_[k], layers_[k]->weight, layers_[k]->bias});
  return out;
}

}  // namespace metarl
