#include "agents/policy/network_init.h"

#include "core/error.h"

namespace metarl {

InitScheme init_scheme_from_name(const std::string& name) {
  if (name == "torch") return InitScheme::Torch;
  if (name == "orthogonal") return InitScheme::Orthogonal;
  if (name == "authors") return InitScheme::Authors;
  throw Error("unknown init scheme '" + name + "' (expected torch, orthogonal or authors)");
}

void init_recurrent(torch::nn::Module& recurrent, InitScheme scheme) {
  if (scheme == InitScheme::Torch) return;
  torch::NoGradGuard no_grad;
  for (auto& p : recurrent.named_parameters(false)) {
    if (p.key().rfind("weight", 0) == 0)
      torch::nn::init::orthogonal_(p.value());
    else
      p.value().zero_();
  }
}

void init_linear(torch::nn::Linear& layer, InitScheme scheme, double gain) {
  if (scheme != InitScheme::Authors) return;
  torch::NoGradGuard no_grad;
  torch::Tensor& w = layer->weight;
  w.normal_(0.0, 1.0);
  w.mul_(gain / w.pow(2).sum(1, /*keepdim=*/true).sqrt());
  layer->bias.zero_();
}

}  // namespace metarl
