#include "agents/trainer/flat_adam.h"

#include <Eigen/Core>
#include <algorithm>
#include <cmath>

#include "core/error.h"

namespace metarl {

double clip_flat_gradient(const FlatParameters& flat, double max_norm) {
  const torch::Tensor& grad = flat.tensor().grad();
  if (!grad.defined()) return 0.0;
  if (grad.scalar_type() != torch::kFloat) return torch::nn::utils::clip_grad_norm_(flat.as_list(), max_norm);
  Eigen::Map<Eigen::ArrayXf> g(grad.data_ptr<float>(), grad.numel());
  // Float squares summed by Eigen's vector lanes in blocks, the blocks' sums in double.
  constexpr int64_t kBlock = 4096;
  double sum = 0;
  for (int64_t k = 0; k < g.size(); k += kBlock)
    sum += static_cast<double>(g.segment(k, std::min(kBlock, g.size() - k)).square().sum());
  const double norm = std::sqrt(sum);
  // In float, as torch's tensor arithmetic: max_norm / (norm + 1e-6), clamped to at most 1.
  const float coef = static_cast<float>(max_norm) / (static_cast<float>(norm) + 1e-6F);
  if (coef < 1.0F || std::isnan(coef)) {
    g *= coef;
    grad.unsafeGetTensorImpl()->bump_version();
  }
  return norm;
}

void adam_step_flat(torch::optim::Adam& optimizer, const FlatParameters& flat) {
  auto& groups = optimizer.param_groups();
  if (groups.size() != 1 || groups[0].params().size() != 1 || !groups[0].params()[0].is_same(flat.tensor()))
    throw Error("adam_step_flat: the optimizer must hold the flat parameter alone");
  const auto& o = static_cast<const torch::optim::AdamOptions&>(groups[0].options());
  auto& state = optimizer.state();
  if (state.size() != 1 || o.weight_decay() != 0 || o.amsgrad() || !flat.tensor().grad().defined() ||
      flat.tensor().scalar_type() != torch::kFloat) {
    optimizer.step();
    return;
  }
  auto& s = static_cast<torch::optim::AdamParamState&>(*state.begin()->second);
  s.step(s.step() + 1);
  const double beta1 = std::get<0>(o.betas()), beta2 = std::get<1>(o.betas());
  const double bias_correction1 = 1 - std::pow(beta1, static_cast<double>(s.step()));
  const double bias_correction2 = 1 - std::pow(beta2, static_cast<double>(s.step()));
  // torch's scalars enter its float kernels as floats.
  const auto b1 = static_cast<float>(beta1), b2 = static_cast<float>(beta2);
  const auto a1 = static_cast<float>(1 - beta1), a2 = static_cast<float>(1 - beta2);
  const auto sqrt_bc2 = static_cast<float>(std::sqrt(bias_correction2));
  const auto eps = static_cast<float>(o.eps()), step_size = static_cast<float>(-o.lr() / bias_correction1);
  const int64_t n = flat.numel();
  Eigen::Map<Eigen::ArrayXf> p(flat.tensor().data_ptr<float>(), n), m(s.exp_avg().data_ptr<float>(), n),
      v(s.exp_avg_sq().data_ptr<float>(), n);
  const Eigen::Map<const Eigen::ArrayXf> g(flat.tensor().grad().data_ptr<float>(), n);
  // One vectorized pass each (Eigen's expression templates fuse the element-wise terms).
  m = m * b1 + a1 * g;
  v = v * b2 + a2 * g * g;
  p += step_size * (m / (v.sqrt() / sqrt_bc2 + eps));
  // Written through the data pointer: the version counter (shared with the parameters'
  // views) moves as after torch's in-place step, so caches keyed by it (ActingStep's
  // transposed weights) see the change.
  flat.tensor().unsafeGetTensorImpl()->bump_version();
}

}  // namespace metarl
