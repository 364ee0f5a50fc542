#include "agents/policy/linear_kernel.h"

#include <algorithm>

#include "agents/blas/gemm.h"
#include "core/error.h"

namespace metarl {
namespace {

using torch::Tensor;
using torch::autograd::AutogradContext;
using torch::autograd::variable_list;

class LinearFunction : public torch::autograd::Function<LinearFunction> {
 public:
  static Tensor forward(AutogradContext* ctx, const Tensor& x, const Tensor& w, const Tensor& b) {
    const int64_t K = x.size(0), in = x.size(1), out = w.size(0);
    Tensor y = torch::empty({K, out}, x.options().requires_grad(false));
    AT_DISPATCH_FLOATING_TYPES(x.scalar_type(), "linear_rows_node", [&] {
      linear_rows<scalar_t>(K, out, in, x.data_ptr<scalar_t>(), in, w.data_ptr<scalar_t>(), b.data_ptr<scalar_t>(),
                            y.data_ptr<scalar_t>(), out);
    });
    ctx->save_for_backward({x, w});
    return y;
  }

  static variable_list backward(AutogradContext* ctx, variable_list grad_outputs) {
    const auto saved = ctx->get_saved_variables();
    const Tensor &x = saved[0], &w = saved[1];
    const Tensor dy = grad_outputs[0].contiguous();
    const int64_t K = x.size(0), in = x.size(1), out = w.size(0);
    const auto opt = x.options().requires_grad(false);
    Tensor dw = torch::empty({out, in}, opt), db = torch::empty({out}, opt);
    Tensor dx = x.requires_grad() ? torch::empty({K, in}, opt) : Tensor();
    AT_DISPATCH_FLOATING_TYPES(x.scalar_type(), "linear_rows_node_backward", [&] {
      const scalar_t* g = dy.data_ptr<scalar_t>();
      gemm_at_b<scalar_t>(out, in, K, g, out, x.data_ptr<scalar_t>(), in, scalar_t(0), dw.data_ptr<scalar_t>(), in);
      column_sums(g, K, out, out, db.data_ptr<scalar_t>());
      if (dx.defined())
        gemm_rows<scalar_t>(K, in, out, g, out, w.data_ptr<scalar_t>(), in, false, scalar_t(0), dx.data_ptr<scalar_t>(),
                            in);
    });
    return {dx, dw, db};
  }
};

struct StreamLayout {
  std::vector<int64_t> offsets, widths;
};

class EmbeddingFunction : public torch::autograd::Function<EmbeddingFunction> {
 public:
  // weights: w_0, b_0, w_1, b_1, ...
  static Tensor forward(AutogradContext* ctx, const Tensor& x, at::TensorList weights, const StreamLayout& layout) {
    const int64_t K = x.size(0), D = x.size(1), S = static_cast<int64_t>(layout.offsets.size());
    const int64_t E = weights[0].size(0);
    Tensor y = torch::empty({K, S * E}, x.options().requires_grad(false));
    AT_DISPATCH_FLOATING_TYPES(x.scalar_type(), "embedding_rows_node", [&] {
      scalar_t* out = y.data_ptr<scalar_t>();
      for (int64_t s = 0; s < S; ++s)
        linear_rows<scalar_t>(K, E, layout.widths[s], x.data_ptr<scalar_t>() + layout.offsets[s], D,
                              weights[2 * s].data_ptr<scalar_t>(), weights[2 * s + 1].data_ptr<scalar_t>(), out + s * E,
                              S * E);
      for (int64_t k = 0; k < K * S * E; ++k) out[k] = out[k] > scalar_t(0) ? out[k] : scalar_t(0);
    });
    std::vector<Tensor> saved{x, y};
    ctx->save_for_backward(saved);
    ctx->saved_data["offsets"] = layout.offsets;
    ctx->saved_data["widths"] = layout.widths;
    ctx->saved_data["embed"] = E;
    return y;
  }

  static variable_list backward(AutogradContext* ctx, variable_list grad_outputs) {
    const auto saved = ctx->get_saved_variables();
    const Tensor &x = saved[0], &y = saved[1];
    const std::vector<int64_t> offsets = ctx->saved_data["offsets"].toIntVector();
    const std::vector<int64_t> widths = ctx->saved_data["widths"].toIntVector();
    const int64_t E = ctx->saved_data["embed"].toInt(), S = static_cast<int64_t>(offsets.size());
    const int64_t K = x.size(0), D = x.size(1);
    Tensor d = grad_outputs[0].contiguous().clone();
    variable_list grads{Tensor()};  // x: data, no gradient
    const auto opt = x.options().requires_grad(false);
    AT_DISPATCH_FLOATING_TYPES(x.scalar_type(), "embedding_rows_node_backward", [&] {
      scalar_t* dp = d.data_ptr<scalar_t>();
      const scalar_t* yp = y.data_ptr<scalar_t>();
      for (int64_t k = 0; k < K * S * E; ++k)
        if (!(yp[k] > scalar_t(0))) dp[k] = scalar_t(0);  // the ReLU passes where its output is positive
      for (int64_t s = 0; s < S; ++s) {
        Tensor dw = torch::empty({E, widths[s]}, opt), db = torch::empty({E}, opt);
        gemm_at_b<scalar_t>(E, widths[s], K, dp + s * E, S * E, x.data_ptr<scalar_t>() + offsets[s], D, scalar_t(0),
                            dw.data_ptr<scalar_t>(), widths[s]);
        column_sums(dp + s * E, K, E, S * E, db.data_ptr<scalar_t>());
        grads.push_back(dw);
        grads.push_back(db);
      }
    });
    grads.push_back(Tensor());  // the layout
    return grads;
  }
};

}  // namespace

torch::Tensor linear_rows_node(const torch::Tensor& x, const torch::Tensor& w, const torch::Tensor& b) {
  if (x.dim() != 2 || w.dim() != 2 || x.size(1) != w.size(1) || b.numel() != w.size(0))
    throw Error("linear_rows_node: the input and the layer's shapes do not fit");
  if (!w.is_contiguous() || !b.is_contiguous()) throw Error("linear_rows_node: the layer's weights must be contiguous");
  return LinearFunction::apply(x.contiguous(), w, b);
}

torch::Tensor embedding_rows_node(const torch::Tensor& x, const std::vector<EmbeddingStream>& streams) {
  if (x.dim() != 2 || streams.empty()) throw Error("embedding_rows_node: inputs [K, D] and at least one stream");
  StreamLayout layout;
  std::vector<Tensor> weights;
  for (const EmbeddingStream& s : streams) {
    if (s.offset + s.width > x.size(1) || s.w.size(1) != s.width || s.w.size(0) != streams[0].w.size(0) ||
        !s.w.is_contiguous() || !s.b.is_contiguous())
      throw Error("embedding_rows_node: a stream does not fit the inputs or the embedding width");
    layout.offsets.push_back(s.offset);
    layout.widths.push_back(s.width);
    weights.push_back(s.w);
    weights.push_back(s.b);
  }
  return EmbeddingFunction::apply(x.contiguous(), at::TensorList(weights), layout);
}

}  // namespace metarl
