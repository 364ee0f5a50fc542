#include "agents/trainer/flat_parameters.h"

#include "core/error.h"

namespace metarl {

FlatParameters::FlatParameters(std::vector<torch::Tensor> params) : params_(std::move(params)) {
  if (params_.empty()) throw Error("FlatParameters: no parameters");
  repack();
}

void FlatParameters::repack() {
  torch::NoGradGuard no_grad;
  int64_t total = 0;
  for (const auto& p : params_) total += p.numel();
  // On a repack the buffers are kept: the optimizer holds (and keys its state by) the flat
  // tensor, so the loaded values move into it.
  const bool fresh = !flat_.defined();
  if (fresh) {
    flat_ = torch::empty({total});
    flat_grad_ = torch::zeros({total});
  } else if (flat_.numel() != total) {
    throw Error("FlatParameters: the parameters changed size");
  }
  int64_t offset = 0;
  for (auto& p : params_) {
    const int64_t n = p.numel();
    torch::Tensor view = flat_.narrow(0, offset, n).view(p.sizes());
    view.copy_(p);
    p.set_data(view);
    // Autograd accumulates into an existing gradient in place, so the views stay views.
    p.mutable_grad() = flat_grad_.narrow(0, offset, n).view(p.sizes());
    offset += n;
  }
  flat_.mutable_grad() = flat_grad_;
}

}  // namespace metarl
