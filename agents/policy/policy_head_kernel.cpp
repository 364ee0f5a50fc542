#include "agents/policy/policy_head_kernel.h"

#include <Eigen/Core>
#include <algorithm>

#include "agents/blas/gemm.h"
#include "core/error.h"

namespace metarl {
namespace {

using torch::Tensor;
using torch::autograd::AutogradContext;
using torch::autograd::variable_list;

class PolicyHeadFunction : public torch::autograd::Function<PolicyHeadFunction> {
 public:
  static variable_list forward(AutogradContext* ctx, const Tensor& x, const Tensor& w_h, const Tensor& b_h,
                               const Tensor& w_a, const Tensor& b_a, const Tensor& w_c, const Tensor& b_c) {
    const int64_t K = x.size(0), in = x.size(1), M = w_h.size(0), A = w_a.size(0);
    const auto opt = x.options().requires_grad(false);
    Tensor z = torch::empty({K, M}, opt), logits = torch::empty({K, A}, opt), values = torch::empty({K}, opt);
    AT_DISPATCH_FLOATING_TYPES(x.scalar_type(), "policy_head_forward", [&] {
      scalar_t* zp = z.data_ptr<scalar_t>();
      linear_rows<scalar_t>(K, M, in, x.data_ptr<scalar_t>(), in, w_h.data_ptr<scalar_t>(), b_h.data_ptr<scalar_t>(),
                            zp, M);
      Eigen::Map<Eigen::Array<scalar_t, Eigen::Dynamic, 1>> pre(zp, K * M);
      pre = pre.tanh();  // vectorized (libm's scalar tanhf is several times slower)
      linear_rows<scalar_t>(K, A, M, zp, M, w_a.data_ptr<scalar_t>(), b_a.data_ptr<scalar_t>(),
                            logits.data_ptr<scalar_t>(), A);
      linear_rows<scalar_t>(K, 1, M, zp, M, w_c.data_ptr<scalar_t>(), b_c.data_ptr<scalar_t>(),
                            values.data_ptr<scalar_t>(), 1);
    });
    ctx->save_for_backward({x, w_h, w_a, w_c, z});
    return {logits, values};
  }

  static variable_list backward(AutogradContext* ctx, variable_list grad_outputs) {
    const auto saved = ctx->get_saved_variables();
    const Tensor &x = saved[0], &w_h = saved[1], &w_a = saved[2], &w_c = saved[3], &z = saved[4];
    const Tensor d_logits = grad_outputs[0].contiguous(), d_values = grad_outputs[1].contiguous();
    const int64_t K = x.size(0), in = x.size(1), M = w_h.size(0), A = w_a.size(0);
    const auto opt = x.options().requires_grad(false);
    Tensor d_pre = torch::empty({K, M}, opt);
    Tensor d_wh = torch::empty({M, in}, opt), d_bh = torch::empty({M}, opt);
    Tensor d_wa = torch::empty({A, M}, opt), d_ba = torch::empty({A}, opt);
    Tensor d_wc = torch::empty({1, M}, opt), d_bc = torch::empty({1}, opt);
    Tensor d_x = x.requires_grad() ? torch::empty({K, in}, opt) : Tensor();
    AT_DISPATCH_FLOATING_TYPES(x.scalar_type(), "policy_head_backward", [&] {
      const scalar_t *dl = d_logits.data_ptr<scalar_t>(), *dv = d_values.data_ptr<scalar_t>();
      const scalar_t* zp = z.data_ptr<scalar_t>();
      scalar_t* dp = d_pre.data_ptr<scalar_t>();
      // dz = d_logits W_a + d_values W_c, then through the tanh: (1 - z^2).
      gemm_rows<scalar_t>(K, M, A, dl, A, w_a.data_ptr<scalar_t>(), M, false, scalar_t(0), dp, M);
      gemm_rows<scalar_t>(K, M, 1, dv, 1, w_c.data_ptr<scalar_t>(), M, false, scalar_t(1), dp, M);
      for (int64_t k = 0; k < K * M; ++k) dp[k] *= scalar_t(1) - zp[k] * zp[k];
      gemm_at_b<scalar_t>(A, M, K, dl, A, zp, M, scalar_t(0), d_wa.data_ptr<scalar_t>(), M);
      column_sums(dl, K, A, A, d_ba.data_ptr<scalar_t>());
      gemm_at_b<scalar_t>(1, M, K, dv, 1, zp, M, scalar_t(0), d_wc.data_ptr<scalar_t>(), M);
      column_sums(dv, K, 1, 1, d_bc.data_ptr<scalar_t>());
      gemm_at_b<scalar_t>(M, in, K, dp, M, x.data_ptr<scalar_t>(), in, scalar_t(0), d_wh.data_ptr<scalar_t>(), in);
      column_sums(dp, K, M, M, d_bh.data_ptr<scalar_t>());
      if (d_x.defined())
        gemm_rows<scalar_t>(K, in, M, dp, M, w_h.data_ptr<scalar_t>(), in, false, scalar_t(0), d_x.data_ptr<scalar_t>(),
                            in);
    });
    return {d_x, d_wh, d_bh, d_wa, d_ba, d_wc, d_bc};
  }
};

}  // namespace

PolicyHeadOutput policy_head(const torch::Tensor& x, const PolicyHeadWeights& w) {
  if (x.dim() != 2 || x.size(1) != w.w_hidden.size(1) || w.w_actor.size(1) != w.w_hidden.size(0) ||
      w.w_critic.size(0) != 1 || w.w_critic.size(1) != w.w_hidden.size(0))
    throw Error("policy_head: the input and the layers' shapes do not fit");
  for (const Tensor* t : {&w.w_hidden, &w.b_hidden, &w.w_actor, &w.b_actor, &w.w_critic, &w.b_critic})
    if (!t->is_contiguous()) throw Error("policy_head: the layers' weights must be contiguous");
  const variable_list out =
      PolicyHeadFunction::apply(x.contiguous(), w.w_hidden, w.b_hidden, w.w_actor, w.b_actor, w.w_critic, w.b_critic);
  return {out[0], out[1]};
}

}  // namespace metarl
