#pragma once
// Initial weights (method §3.1). LibTorch's defaults draw every weight from U(±1/sqrt(fan_in));
// the authors initialize the recurrent layer's weights orthogonally with zero biases and
// their encoder and policy Linear layers "normc" (each output row a Gaussian vector scaled
// to norm `gain`, gain 5/3 for tanh) with zero biases. Embeddings and decoders keep the
// LibTorch default in both schemes, as in the authors' code.
#include <torch/torch.h>

#include <string>

namespace metarl {

enum class InitScheme {
  Torch,       // LibTorch's defaults everywhere
  Orthogonal,  // orthogonal recurrent weights, zero recurrent biases; Linear layers as Torch
  Authors,     // Orthogonal, and normc (gain 5/3) with zero biases for the encoder/policy Linears
};

// "torch" | "orthogonal" | "authors"; throws metarl::Error on anything else.
InitScheme init_scheme_from_name(const std::string& name);

// The gain the authors use for tanh layers (torch.nn.init.calculate_gain("tanh")).
constexpr double kTanhGain = 5.0 / 3.0;

// A one-layer torch::nn::RNN or GRU: every weight_* orthogonal (rows orthonormal, or columns
// when the matrix is taller than wide), every bias_* zero. No-op for InitScheme::Torch.
void init_recurrent(torch::nn::Module& recurrent, InitScheme scheme);
// A Linear layer of the encoder or policy path: normc with `gain` and zero bias under
// InitScheme::Authors, untouched otherwise.
void init_linear(torch::nn::Linear& layer, InitScheme scheme, double gain = kTanhGain);

}  // namespace metarl
