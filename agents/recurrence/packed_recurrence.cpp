#include "agents/recurrence/packed_recurrence.h"

#include <Eigen/Core>
#include <algorithm>
#include <cmath>

#include "agents/blas/gemm.h"
#include "core/error.h"

namespace metarl {
namespace {

using torch::Tensor;
using torch::autograd::AutogradContext;
using torch::autograd::variable_list;

// Row-major [rows, cols] views for the gate arithmetic: Eigen's vectorized tanh and exp
// (libm's scalar tanhf was an eighth of a predictive update).
template <typename T>
using Rows = Eigen::Map<Eigen::Array<T, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>;
template <typename T>
using ConstRows = Eigen::Map<const Eigen::Array<T, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>;

template <typename A>
auto sigmoid(const A& a) {
  return (1 + (-a).exp()).inverse();
}

struct Layout {
  std::vector<int64_t> batch_sizes, offsets;
  int64_t rows = 0;
  explicit Layout(std::vector<int64_t> sizes) : batch_sizes(std::move(sizes)) {
    for (int64_t n : batch_sizes) offsets.push_back(rows), rows += n;
  }
  int64_t steps() const { return static_cast<int64_t>(batch_sizes.size()); }
};

// The state each packed row starts from: h0 for step 0, the same env's state at t - 1 after.
template <typename scalar_t>
void previous_states(const scalar_t* states, const scalar_t* h0, const Layout& l, int64_t H, scalar_t* prev) {
  for (int64_t t = 0; t < l.steps(); ++t) {
    const scalar_t* from = t == 0 ? h0 : states + l.offsets[t - 1] * H;
    std::copy(from, from + l.batch_sizes[t] * H, prev + l.offsets[t] * H);
  }
}

// h' = cell(x-gates gx [n, G H], h-gates gh [n, G H], h [n, H]) into out [n, H].
template <typename scalar_t>
void cell_rows(bool gru, const scalar_t* gx, const scalar_t* gh, const scalar_t* h, scalar_t* out, int64_t n,
               int64_t H) {
  Rows<scalar_t> o(out, n, H);
  if (!gru) {
    o = (ConstRows<scalar_t>(gx, n, H) + ConstRows<scalar_t>(gh, n, H)).tanh();
    return;
  }
  const ConstRows<scalar_t> x(gx, n, 3 * H), g(gh, n, 3 * H), hp(h, n, H);
  const auto r = sigmoid(x.leftCols(H) + g.leftCols(H)).eval();
  const auto z = sigmoid(x.middleCols(H, H) + g.middleCols(H, H)).eval();
  const auto c = (x.rightCols(H) + r * g.rightCols(H)).tanh().eval();
  o = (1 - z) * c + z * hp;
}

template <typename scalar_t>
void forward_steps(bool gru, const scalar_t* gx, const scalar_t* h0, const scalar_t* w_hh_t, const scalar_t* b_hh,
                   const Layout& l, int64_t H, scalar_t* gh, scalar_t* states) {
  const int64_t GH = (gru ? 3 : 1) * H;
  for (int64_t t = 0; t < l.steps(); ++t) {
    const int64_t n = l.batch_sizes[t];
    const scalar_t* prev = t == 0 ? h0 : states + l.offsets[t - 1] * H;
    affine_rows<scalar_t>(n, GH, H, prev, H, w_hh_t, b_hh, gh, GH);
    cell_rows<scalar_t>(gru, gx + l.offsets[t] * GH, gh, prev, states + l.offsets[t] * H, n, H);
  }
}

Tensor forward_states(bool gru, const Tensor& x, const Tensor& h0, const Tensor& w_ih, const Tensor& w_hh,
                      const Tensor& b_ih, const Tensor& b_hh, const Layout& l) {
  const int64_t H = w_hh.size(1);
  const Tensor gx = torch::addmm(b_ih, x, w_ih.t());  // every step's input gates in one product
  Tensor states = torch::empty({l.rows, H}, x.options());
  Tensor gh = torch::empty({l.steps() ? l.batch_sizes[0] : 0, w_hh.size(0)}, x.options());
  // W_hh^T once for all steps: the layout BLAS multiplies a few rows by fastest (blas/gemm.h).
  const Tensor w_t = w_hh.t().contiguous(), b = b_hh.contiguous();
  AT_DISPATCH_FLOATING_TYPES(x.scalar_type(), "packed_recurrence_forward", [&] {
    forward_steps<scalar_t>(gru, gx.data_ptr<scalar_t>(), h0.data_ptr<scalar_t>(), w_t.data_ptr<scalar_t>(),
                            b.data_ptr<scalar_t>(), l, H, gh.data_ptr<scalar_t>(), states.data_ptr<scalar_t>());
  });
  return states;
}

// Backward of one step's n rows: from dh (the state's full gradient) to the pre-activation
// gradients d_gx, d_gh [n, G H] and the direct part of dh_prev (GRU: dh z; tanh: none).
template <typename scalar_t>
void cell_backward_rows(bool gru, const scalar_t* dh, const scalar_t* s, const scalar_t* gx, const scalar_t* gh,
                        const scalar_t* hp, scalar_t* d_gx, scalar_t* d_gh, scalar_t* direct, int64_t n, int64_t H) {
  const ConstRows<scalar_t> d(dh, n, H);
  if (!gru) {
    const ConstRows<scalar_t> state(s, n, H);
    Rows<scalar_t>(d_gx, n, H) = d * (1 - state.square());  // d_gh is d_gx
    return;
  }
  const ConstRows<scalar_t> x(gx, n, 3 * H), g(gh, n, 3 * H), h(hp, n, H);
  const auto r = sigmoid(x.leftCols(H) + g.leftCols(H)).eval();
  const auto z = sigmoid(x.middleCols(H, H) + g.middleCols(H, H)).eval();
  const auto c = (x.rightCols(H) + r * g.rightCols(H)).tanh().eval();
  const auto da_n = (d * (1 - z) * (1 - c.square())).eval();
  const auto da_r = (da_n * g.rightCols(H) * r * (1 - r)).eval();
  const auto da_z = (d * (h - c) * z * (1 - z)).eval();
  Rows<scalar_t> dx(d_gx, n, 3 * H), dg(d_gh, n, 3 * H);
  dx.leftCols(H) = dg.leftCols(H) = da_r;
  dx.middleCols(H, H) = dg.middleCols(H, H) = da_z;
  dx.rightCols(H) = da_n;
  dg.rightCols(H) = da_n * r;
  Rows<scalar_t>(direct, n, H) = d * z;
}

// The same from the gates the acting step recorded [n, 4 H] (r | z | n | W_hn h + b_hn):
// no recomputation of the gates' products or of their sigmoids and tanh.
template <typename scalar_t>
void cell_backward_recorded(const scalar_t* dh, const scalar_t* gates, int64_t gates_stride, const scalar_t* hp,
                            scalar_t* d_gx, scalar_t* d_gh, scalar_t* direct, int64_t n, int64_t H) {
  const ConstRows<scalar_t> d(dh, n, H), h(hp, n, H);
  const Eigen::Map<const Eigen::Array<scalar_t, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>, 0,
                   Eigen::OuterStride<>>
      g(gates, n, 4 * H, Eigen::OuterStride<>(gates_stride));
  const auto r = g.leftCols(H), z = g.middleCols(H, H), c = g.middleCols(2 * H, H), hn = g.rightCols(H);
  const auto da_n = (d * (1 - z) * (1 - c.square())).eval();
  const auto da_r = (da_n * hn * r * (1 - r)).eval();
  Rows<scalar_t> dx(d_gx, n, 3 * H), dg(d_gh, n, 3 * H);
  dx.leftCols(H) = dg.leftCols(H) = da_r;
  dx.middleCols(H, H) = dg.middleCols(H, H) = d * (h - c) * z * (1 - z);
  dx.rightCols(H) = da_n;
  dg.rightCols(H) = da_n * r;
  Rows<scalar_t>(direct, n, H) = d * z;
}

// The backward through time: from each state's gradient from above (d_states) to the gates'
// pre-activation gradients of every step; returns nothing, leaves dL/dh0 in carry[0, n_0).
template <typename scalar_t>
void backward_steps(bool gru, const scalar_t* d_states, const scalar_t* states, const scalar_t* prev,
                    const scalar_t* gx, const scalar_t* gh, const scalar_t* recorded, const scalar_t* w_hh,
                    const Layout& l, int64_t H, scalar_t* d_gx, scalar_t* d_gh, scalar_t* carry, scalar_t* dh,
                    scalar_t* direct) {
  const int64_t GH = (gru ? 3 : 1) * H;
  for (int64_t t = l.steps() - 1; t >= 0; --t) {
    const int64_t n = l.batch_sizes[t], carried = t + 1 < l.steps() ? l.batch_sizes[t + 1] : 0;
    const int64_t row = l.offsets[t];
    std::copy(d_states + row * H, d_states + (row + n) * H, dh);
    for (int64_t k = 0; k < carried * H; ++k) dh[k] += carry[k];
    if (recorded)  // the record's rows: the state (H), then the gates (4 H)
      cell_backward_recorded<scalar_t>(dh, recorded + row * 5 * H + H, 5 * H, prev + row * H, d_gx + row * GH,
                                       d_gh + row * GH, direct, n, H);
    else
      cell_backward_rows<scalar_t>(gru, dh, states + row * H, gru ? gx + row * GH : nullptr,
                                   gru ? gh + row * GH : nullptr, prev + row * H, d_gx + row * GH, d_gh + row * GH,
                                   direct, n, H);
    // dL/dh_{t-1} through this step: d_gh W_hh (+ dh z for the GRU).
    if (gru) std::copy(direct, direct + n * H, carry);
    gemm_rows<scalar_t>(n, H, GH, d_gh + row * GH, GH, w_hh, H, false, gru ? scalar_t(1) : scalar_t(0), carry, H);
  }
}

struct RecurrenceArgs {
  bool gru = false;
  std::vector<int64_t> batch_sizes;
  Tensor computed;
  Tensor record;  // a GRU's acting record [K, 5 H] (states and gates), or undefined
};

class PackedRecurrenceFunction : public torch::autograd::Function<PackedRecurrenceFunction> {
 public:
  static Tensor forward(AutogradContext* ctx, const Tensor& x, const Tensor& h0, const Tensor& w_ih, const Tensor& w_hh,
                        const Tensor& b_ih, const Tensor& b_hh, const RecurrenceArgs& args) {
    const Layout l(args.batch_sizes);
    Tensor states =
        args.computed.defined() ? args.computed : forward_states(args.gru, x, h0, w_ih, w_hh, b_ih, b_hh, l);
    ctx->save_for_backward({x, h0, w_ih, w_hh, b_ih, b_hh, states});
    ctx->saved_data["gru"] = args.gru;
    ctx->saved_data["record"] = args.record;
    ctx->saved_data["batch_sizes"] = args.batch_sizes;
    return states;
  }

  static variable_list backward(AutogradContext* ctx, variable_list grad_outputs) {
    const auto saved = ctx->get_saved_variables();
    const Tensor &x = saved[0], &h0 = saved[1], &w_ih = saved[2], &w_hh = saved[3], &b_ih = saved[4], &b_hh = saved[5],
                 &states = saved[6];
    const bool gru = ctx->saved_data["gru"].toBool();
    const Layout l(ctx->saved_data["batch_sizes"].toIntVector());
    const int64_t H = w_hh.size(1), GH = w_hh.size(0);
    const Tensor d_states = grad_outputs[0].defined() ? grad_outputs[0].contiguous() : torch::zeros_like(states);
    const Tensor w = w_hh.contiguous();
    Tensor prev = torch::empty_like(states);
    AT_DISPATCH_FLOATING_TYPES(x.scalar_type(), "packed_recurrence_previous", [&] {
      previous_states<scalar_t>(states.data_ptr<scalar_t>(), h0.data_ptr<scalar_t>(), l, H, prev.data_ptr<scalar_t>());
    });
    // The GRU's backward needs its gates: as the acting step recorded them, or recomputed for
    // all steps in two products.
    const Tensor recorded = ctx->saved_data["record"].isTensor() ? ctx->saved_data["record"].toTensor() : Tensor();
    const bool recompute = gru && !recorded.defined();
    const Tensor gx = recompute ? torch::addmm(b_ih, x, w_ih.t()) : Tensor();
    const Tensor gh = recompute ? torch::addmm(b_hh, prev, w_hh.t()) : Tensor();
    Tensor d_gx = torch::empty({l.rows, GH}, x.options());
    Tensor d_gh = gru ? torch::empty({l.rows, GH}, x.options()) : d_gx;
    const int64_t n0 = l.steps() ? l.batch_sizes[0] : 0;
    Tensor carry = torch::zeros({n0, H}, x.options());  // dL/dh_{t-1} through step t
    Tensor dh = torch::empty({n0, H}, x.options()), direct = torch::zeros({n0, H}, x.options());
    AT_DISPATCH_FLOATING_TYPES(x.scalar_type(), "packed_recurrence_backward", [&] {
      backward_steps<scalar_t>(gru, d_states.data_ptr<scalar_t>(), states.data_ptr<scalar_t>(),
                               prev.data_ptr<scalar_t>(), recompute ? gx.data_ptr<scalar_t>() : nullptr,
                               recompute ? gh.data_ptr<scalar_t>() : nullptr,
                               recorded.defined() ? recorded.data_ptr<scalar_t>() : nullptr, w.data_ptr<scalar_t>(), l,
                               H, d_gx.data_ptr<scalar_t>(), d_gh.data_ptr<scalar_t>(), carry.data_ptr<scalar_t>(),
                               dh.data_ptr<scalar_t>(), direct.data_ptr<scalar_t>());
    });
    const bool want_h0 = h0.requires_grad();
    Tensor d_h0;
    if (want_h0) {
      d_h0 = torch::zeros_like(h0);
      d_h0.narrow(0, 0, n0).copy_(carry);
    }
    // The weights' gradients and the inputs': one product each over all steps, on raw buffers.
    const int64_t in = x.size(1);
    const auto opt = x.options().requires_grad(false);
    Tensor d_x = x.requires_grad() ? torch::empty({l.rows, in}, opt) : Tensor();
    Tensor d_w_ih = torch::empty({GH, in}, opt), d_w_hh = torch::empty({GH, H}, opt);
    Tensor d_b_ih = torch::empty({GH}, opt), d_b_hh = torch::empty({GH}, opt);
    const Tensor w_in = w_ih.contiguous();
    AT_DISPATCH_FLOATING_TYPES(x.scalar_type(), "packed_recurrence_weights", [&] {
      const scalar_t *gx_p = d_gx.data_ptr<scalar_t>(), *gh_p = d_gh.data_ptr<scalar_t>();
      if (d_x.defined())
        gemm_rows<scalar_t>(l.rows, in, GH, gx_p, GH, w_in.data_ptr<scalar_t>(), in, false, scalar_t(0),
                            d_x.data_ptr<scalar_t>(), in);
      gemm_at_b<scalar_t>(GH, in, l.rows, gx_p, GH, x.data_ptr<scalar_t>(), in, scalar_t(0),
                          d_w_ih.data_ptr<scalar_t>(), in);
      gemm_at_b<scalar_t>(GH, H, l.rows, gh_p, GH, prev.data_ptr<scalar_t>(), H, scalar_t(0),
                          d_w_hh.data_ptr<scalar_t>(), H);
      column_sums<scalar_t>(gx_p, l.rows, GH, GH, d_b_ih.data_ptr<scalar_t>());
      column_sums<scalar_t>(gh_p, l.rows, GH, GH, d_b_hh.data_ptr<scalar_t>());
    });
    return {d_x, d_h0, d_w_ih, d_w_hh, d_b_ih, d_b_hh, Tensor()};
  }
};

}  // namespace

RecurrentWeights recurrent_weights(torch::nn::Module& recurrent, bool gru) {
  const auto params = recurrent.named_parameters(false);
  for (const char* name : {"weight_ih_l0", "weight_hh_l0", "bias_ih_l0", "bias_hh_l0"})
    if (!params.contains(name)) throw Error(std::string("recurrent layer without ") + name);
  return {gru, params["weight_ih_l0"], params["weight_hh_l0"], params["bias_ih_l0"], params["bias_hh_l0"]};
}

torch::Tensor packed_recurrence(const RecurrentWeights& w, const torch::Tensor& x, const torch::Tensor& h0,
                                const PackedSteps& steps, const torch::Tensor& computed) {
  const int64_t H = w.w_hh.size(1), K = steps.rows();
  if (w.w_hh.size(0) != (w.gru ? 3 : 1) * H || w.w_ih.size(0) != w.w_hh.size(0))
    throw Error("packed_recurrence: the weights do not match the cell type");
  if (x.dim() != 2 || x.size(0) != K || x.size(1) != w.w_ih.size(1))
    throw Error("packed_recurrence: inputs must be [" + std::to_string(K) + ", " + std::to_string(w.w_ih.size(1)) +
                "]");
  const int64_t n0 = steps.steps() ? steps.batch_sizes[0] : 0;
  if (h0.dim() != 2 || h0.size(0) < n0 || h0.size(1) != H) throw Error("packed_recurrence: h0 must be [n_0, H]");
  RecurrenceArgs args{w.gru, steps.batch_sizes, {}, {}};
  if (computed.defined()) {
    const bool with_gates = w.gru && computed.dim() == 2 && computed.size(1) == 5 * H;
    if (computed.dim() != 2 || computed.size(0) != K || (computed.size(1) != H && !with_gates) ||
        computed.scalar_type() != x.scalar_type())
      throw Error(
          "packed_recurrence: the computed states must be [K, H] (a GRU's also [K, 5 H], with its gates) of "
          "the inputs' type");
    if (with_gates) {
      args.record = computed.detach().contiguous();
      args.computed = args.record.narrow(1, 0, H).clone();
    } else {
      // A fresh tensor: the function's output must not be a view or another graph's node.
      args.computed = computed.is_view() || computed.requires_grad() ? computed.detach().clone() : computed;
    }
  }
  return PackedRecurrenceFunction::apply(x.contiguous(), h0.contiguous(), w.w_ih, w.w_hh, w.b_ih, w.b_hh, args);
}

torch::Tensor packed_states_from_zero(torch::nn::Module& recurrent, bool gru, const torch::Tensor& x,
                                      const PackedSteps& steps, const torch::Tensor& computed) {
  const RecurrentWeights w = recurrent_weights(recurrent, gru);
  const torch::Tensor h0 = torch::zeros({steps.steps() > 0 ? steps.batch_sizes[0] : 0, w.w_hh.size(1)}, x.options());
  return packed_recurrence(w, x, h0, steps, computed);
}

}  // namespace metarl
