#include "agents/predictive/vae_kernel.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "agents/blas/gemm.h"
#include "core/error.h"

namespace metarl {
namespace {

using torch::Tensor;
using torch::autograd::AutogradContext;
using torch::autograd::variable_list;

// One decoder over the pairs. Its first layer is split by its inputs: u W1^T = m W1_m^T +
// a W1_a^T, and the latent depends only on the pair's latent row and the action only on its
// decoded row, so both parts are one product over the K rows, added per pair (under
// vae.decode episode there are ~T times more pairs than rows). Hidden h after the ReLU,
// outputs y; then, from the outputs' gradient, the weights' and the latents'.
template <typename T>
struct Decoder {
  const DecoderWeights& w;
  const DecodePairs& pairs;
  int64_t K, L, in, hidden, out;
  bool with_action;
  const T* actions;  // row k's action encoding at actions + k * action_stride
  int64_t action_stride;
  std::vector<T> h, y;  // [P, hidden], [P, out]

  Decoder(const DecoderWeights& weights, const DecodePairs& p, int64_t rows, int64_t latent, const T* a,
          int64_t a_stride)
      : w(weights),
        pairs(p),
        K(rows),
        L(latent),
        in(weights.w1.size(1)),
        hidden(weights.w1.size(0)),
        out(weights.w2.size(0)),
        with_action(weights.w1.size(1) > latent),
        actions(a),
        action_stride(a_stride) {}

  void forward(const T* m) {
    const int64_t P = pairs.size();
    const T* w1 = w.w1.data_ptr<T>();
    std::vector<T> from_m(K * hidden), from_a(K * hidden);
    gemm_rows<T>(K, hidden, L, m, L, w1, in, true, T(0), from_m.data(), hidden);
    for (int64_t k = 0; k < K; ++k) std::copy_n(w.b1.data_ptr<T>(), hidden, from_a.data() + k * hidden);
    if (with_action)
      gemm_rows<T>(K, hidden, in - L, actions, action_stride, w1 + L, in, true, T(1), from_a.data(), hidden);
    h.resize(P * hidden);
    y.resize(P * out);
    for (int64_t p = 0; p < P; ++p) {
      const T* a = from_m.data() + pairs.latent[p] * hidden;
      const T* b = from_a.data() + pairs.target[p] * hidden;
      T* row = h.data() + p * hidden;
      for (int64_t j = 0; j < hidden; ++j) row[j] = std::max(a[j] + b[j], T(0));
    }
    linear_rows<T>(P, out, hidden, h.data(), hidden, w.w2.data_ptr<T>(), w.b2.data_ptr<T>(), y.data(), out);
  }

  // d_y [P, out] the loss's gradient at the outputs: returns the four weight gradients and
  // adds the latents' gradient to d_m [K, L].
  std::vector<Tensor> backward(const std::vector<T>& d_y, const T* m, T* d_m) const {
    const int64_t P = pairs.size();
    const auto opt = w.w1.options().requires_grad(false);
    Tensor d_w1 = torch::empty({hidden, in}, opt), d_b1 = torch::empty({hidden}, opt);
    Tensor d_w2 = torch::empty({out, hidden}, opt), d_b2 = torch::empty({out}, opt);
    gemm_at_b<T>(out, hidden, P, d_y.data(), out, h.data(), hidden, T(0), d_w2.data_ptr<T>(), hidden);
    column_sums(d_y.data(), P, out, out, d_b2.data_ptr<T>());
    std::vector<T> d_h(P * hidden);
    gemm_rows<T>(P, hidden, out, d_y.data(), out, w.w2.data_ptr<T>(), hidden, false, T(0), d_h.data(), hidden);
    // Through the ReLU (gradient where its output is positive), then summed per latent row
    // and per decoded row: the two parts of the first layer.
    std::vector<T> by_latent(K * hidden, T(0)), by_target(K * hidden, T(0));
    for (int64_t p = 0; p < P; ++p) {
      T* g = d_h.data() + p * hidden;
      const T* hp = h.data() + p * hidden;
      T* bl = by_latent.data() + pairs.latent[p] * hidden;
      T* bt = by_target.data() + pairs.target[p] * hidden;
      for (int64_t j = 0; j < hidden; ++j) {
        if (!(hp[j] > T(0))) g[j] = T(0);
        bl[j] += g[j];
        bt[j] += g[j];
      }
    }
    T* dw1 = d_w1.data_ptr<T>();
    gemm_at_b<T>(hidden, L, K, by_latent.data(), hidden, m, L, T(0), dw1, in);
    if (with_action)
      gemm_at_b<T>(hidden, in - L, K, by_target.data(), hidden, actions, action_stride, T(0), dw1 + L, in);
    column_sums(by_target.data(), K, hidden, hidden, d_b1.data_ptr<T>());
    gemm_rows<T>(K, L, hidden, by_latent.data(), hidden, w.w1.data_ptr<T>(), in, false, T(1), d_m, L);
    return {d_w1, d_b1, d_w2, d_b2};
  }
};

// v in T, out-of-range values as +-inf (what the same sum in T gives; a plain cast is undefined).
template <typename T>
T narrow(double v) {
  const double top = std::numeric_limits<T>::max();
  return v > top    ? std::numeric_limits<T>::infinity()
         : v < -top ? -std::numeric_limits<T>::infinity()
                    : static_cast<T>(v);
}

// Negative log-likelihood of one outcome and its gradient (times `scale`) at the outputs.
template <typename T>
double bernoulli_nll(T logit, T y, T scale, T* grad) {
  // torch's softplus (threshold 20): linear above it.
  const double l = logit;
  const double e = std::exp(l);
  const double soft = l > 20 ? l : std::log1p(e);
  *grad = scale * static_cast<T>((l > 20 ? 1.0 : e / (e + 1.0)) - static_cast<double>(y));
  return soft - static_cast<double>(y) * l;
}

// In T (float in training, as LibTorch's log_softmax), the sum of exponentials once.
template <typename T>
double categorical_nll(const T* o, int64_t classes, int64_t target, T scale, T* grad) {
  const T top = *std::max_element(o, o + classes);
  T sum = 0;
  for (int64_t c = 0; c < classes; ++c) sum += (grad[c] = std::exp(o[c] - top));
  const T inv = T(1) / sum;
  for (int64_t c = 0; c < classes; ++c) grad[c] = scale * (grad[c] * inv - (c == target ? T(1) : T(0)));
  return static_cast<double>(top - o[target]) + std::log(static_cast<double>(sum));
}

template <typename T>
double gaussian_nll(const T* o, const T* y, int64_t dim, double std_dev, T scale, T* grad) {
  const double log_norm = std::log(std_dev) + 0.5 * std::log(2.0 * M_PI);
  double nll = 0;
  for (int64_t j = 0; j < dim; ++j) {
    const double z = (static_cast<double>(y[j]) - static_cast<double>(o[j])) / std_dev;
    nll += 0.5 * z * z + log_norm;
    grad[j] = scale * static_cast<T>((static_cast<double>(o[j]) - static_cast<double>(y[j])) / (std_dev * std_dev));
  }
  return nll;
}

// First index of the smallest |value - v_c| (torch's argmin).
template <typename T>
int64_t nearest_class(T value, const float* values, int64_t n) {
  int64_t best = 0;
  for (int64_t c = 1; c < n; ++c)
    if (std::abs(value - static_cast<T>(values[c])) < std::abs(value - static_cast<T>(values[best]))) best = c;
  return best;
}

// Categorical observation class: the one-hot's index (first maximum, torch's argmax), or
// obs_dim for the all-zero "no observation".
template <typename T>
int64_t obs_class(const T* obs, int64_t dim) {
  T sum = 0;
  for (int64_t j = 0; j < dim; ++j) sum += obs[j];
  if (sum == T(0)) return dim;
  return std::max_element(obs, obs + dim) - obs;
}

struct KernelArgs {
  const PackedSteps* steps;
  const VAESettings* settings;
  Tensor next, eps;
  bool reward_per_action;
};

struct KernelResult {
  double total = 0, reward_nll = 0, obs_nll = 0, kl = 0;
  std::vector<Tensor> grads;  // d total / d (bottleneck, reward weights, obs weights)
};

template <typename T>
KernelResult compute(const Tensor& bottleneck, const DecoderWeights& rw, const DecoderWeights& ow, const KernelArgs& a,
                     bool want_grads) {
  const VAESettings& s = *a.settings;
  const PackedSteps& steps = *a.steps;
  const int64_t K = steps.rows(), L = bottleneck.size(1) / 2, D = a.next.size(1);
  const T* b = bottleneck.data_ptr<T>();
  const T* next = a.next.data_ptr<T>();
  const T* eps = a.eps.data_ptr<T>();
  const double count = std::max<double>(1.0, static_cast<double>(K));
  const DecodePairs pairs = decode_pairs(steps, s.decode_episode);
  const int64_t P = pairs.size();

  // The reparameterized latents m = mu + exp(logvar / 2) eps.
  std::vector<T> m(K * L), half_std(K * L);
  for (int64_t k = 0; k < K; ++k)
    for (int64_t i = 0; i < L; ++i) {
      const T sd = std::exp(T(0.5) * b[k * 2 * L + L + i]);
      m[k * L + i] = b[k * 2 * L + i] + sd * eps[k * L + i];
      half_std[k * L + i] = T(0.5) * sd * eps[k * L + i];  // dm / dlogvar
    }
  std::vector<T> d_m(K * L, T(0));
  KernelResult r;
  const int64_t Aw = s.action_width;

  // Without steps `next` is null, and an offset from it undefined.
  Decoder<T> rd(rw, pairs, K, L, K > 0 ? next + s.obs_dim : nullptr, D);
  rd.forward(m.data());
  const int64_t heads = a.reward_per_action ? Aw : 1, Ro = rd.out / heads;
  std::vector<T> d_y(P * rd.out, T(0)), sel(Ro), d_sel(Ro);
  double reward_sum = 0;
  for (int64_t p = 0; p < P; ++p) {
    const T* x = next + pairs.target[p] * D;
    const T* action = x + s.obs_dim;
    const T reward = x[s.obs_dim + Aw];
    const T* y = rd.y.data() + p * rd.out;
    if (a.reward_per_action) {  // the action's head: its one-hot weighs the heads' outputs
      std::fill(sel.begin(), sel.end(), T(0));
      for (int64_t h = 0; h < heads; ++h)
        for (int64_t j = 0; j < Ro; ++j) sel[j] += y[h * Ro + j] * action[h];
    } else {
      std::copy(y, y + Ro, sel.begin());
    }
    const T scale = static_cast<T>(pairs.weight[p] / count);
    double nll = 0;
    const float* values = s.reward_values.data_ptr<float>();
    const int64_t classes = s.reward_values.numel();
    switch (s.reward_likelihood) {
      case Likelihood::Bernoulli:
        nll = bernoulli_nll<T>(sel[0], static_cast<T>(nearest_class(reward, values, classes)), scale, d_sel.data());
        break;
      case Likelihood::Categorical:
        nll = categorical_nll<T>(sel.data(), Ro, nearest_class(reward, values, classes), scale, d_sel.data());
        break;
      default:
        nll = gaussian_nll<T>(sel.data(), &reward, 1, s.gaussian_std, scale, d_sel.data());
    }
    reward_sum += pairs.weight[p] * nll;
    T* d = d_y.data() + p * rd.out;
    for (int64_t h = 0; h < heads; ++h)
      for (int64_t j = 0; j < Ro; ++j) d[h * Ro + j] = a.reward_per_action ? d_sel[j] * action[h] : d_sel[j];
  }
  r.reward_nll = reward_sum / count;
  std::vector<Tensor> reward_grads, obs_grads;
  if (want_grads) reward_grads = rd.backward(d_y, m.data(), d_m.data());

  if (ow.defined()) {
    Decoder<T> od(ow, pairs, K, L, K > 0 ? next + s.obs_dim : nullptr, D);
    od.forward(m.data());
    std::vector<T> d_o(P * od.out);
    double obs_sum = 0;
    for (int64_t p = 0; p < P; ++p) {
      const T* obs = next + pairs.target[p] * D;
      const T* y = od.y.data() + p * od.out;
      const T scale = static_cast<T>(pairs.weight[p] / count);
      const double nll = s.obs_likelihood == Likelihood::Categorical
                             ? categorical_nll<T>(y, od.out, obs_class(obs, s.obs_dim), scale, d_o.data() + p * od.out)
                             : gaussian_nll<T>(y, obs, s.obs_dim, s.gaussian_std, scale, d_o.data() + p * od.out);
      obs_sum += pairs.weight[p] * nll;
    }
    r.obs_nll = obs_sum / count;
    if (want_grads) obs_grads = od.backward(d_o, m.data(), d_m.data());
  }

  // KL(q_k || q_prev) with q_prev the same episode's previous posterior, N(0, I) at its first
  // step; the prior is not detached, so its row gets gradient too.
  Tensor d_b = want_grads ? torch::zeros({K, 2 * L}, bottleneck.options().requires_grad(false)) : Tensor();
  T* db = want_grads ? d_b.data_ptr<T>() : nullptr;
  double kl_sum = 0;
  std::vector<int64_t> prev(K, -1);
  for (int64_t t = 1; t < steps.steps(); ++t)
    for (int64_t q = 0; q < steps.batch_sizes[t]; ++q) prev[steps.offsets[t] + q] = steps.offsets[t - 1] + q;
  for (int64_t k = 0; k < K; ++k)
    for (int64_t i = 0; i < L; ++i) {
      const double mq = b[k * 2 * L + i], lq = b[k * 2 * L + L + i];
      const double mp = prev[k] < 0 ? 0.0 : static_cast<double>(b[prev[k] * 2 * L + i]);
      const double lp = prev[k] < 0 ? 0.0 : static_cast<double>(b[prev[k] * 2 * L + L + i]);
      kl_sum += 0.5 * (lp - lq + (std::exp(lq) + (mq - mp) * (mq - mp)) * std::exp(-lp) - 1.0);
    }
  r.kl = kl_sum / count;
  r.total = r.reward_nll + r.obs_nll;
  // At beta_KL 0 (no_kl) the KL stays out of the loss (vae_loss.h says why); under free bits
  // its gradient passes where KL >= free_bits (torch's clamp_min).
  const bool kl_in_loss = s.kl_coef != 0;
  const bool kl_passes = kl_in_loss && (s.free_bits <= 0 || r.kl >= s.free_bits);
  if (kl_in_loss) r.total += s.kl_coef * (s.free_bits > 0 ? std::max(r.kl, s.free_bits) : r.kl);
  if (!want_grads) return r;

  for (int64_t k = 0; k < K; ++k)
    for (int64_t i = 0; i < L; ++i) {
      db[k * 2 * L + i] += d_m[k * L + i];
      db[k * 2 * L + L + i] += d_m[k * L + i] * half_std[k * L + i];
    }
  if (kl_passes) {
    const double c = s.kl_coef / count;
    for (int64_t k = 0; k < K; ++k)
      for (int64_t i = 0; i < L; ++i) {
        const double mq = b[k * 2 * L + i], lq = b[k * 2 * L + L + i];
        const double mp = prev[k] < 0 ? 0.0 : static_cast<double>(b[prev[k] * 2 * L + i]);
        const double lp = prev[k] < 0 ? 0.0 : static_cast<double>(b[prev[k] * 2 * L + L + i]);
        const double inv = std::exp(-lp), diff = mq - mp;
        db[k * 2 * L + i] += narrow<T>(c * diff * inv);
        db[k * 2 * L + L + i] += narrow<T>(c * 0.5 * (std::exp(lq) * inv - 1.0));
        if (prev[k] >= 0) {
          db[prev[k] * 2 * L + i] -= narrow<T>(c * diff * inv);
          db[prev[k] * 2 * L + L + i] += narrow<T>(c * 0.5 * (1.0 - (std::exp(lq) + diff * diff) * inv));
        }
      }
  }
  r.grads.push_back(d_b);
  for (auto& g : reward_grads) r.grads.push_back(g);
  for (auto& g : obs_grads) r.grads.push_back(g);
  return r;
}

DecoderWeights decoder_from(const variable_list& w, size_t first) {
  return {w[first], w[first + 1], w[first + 2], w[first + 3]};
}

class VAELossFunction : public torch::autograd::Function<VAELossFunction> {
 public:
  // inputs: bottleneck, then the reward decoder's four weights, then the observation's (if any).
  static variable_list forward(AutogradContext* ctx, at::TensorList inputs, const KernelArgs& args) {
    const variable_list in(inputs.begin(), inputs.end());
    const DecoderWeights reward = decoder_from(in, 1);
    const DecoderWeights obs = in.size() > 5 ? decoder_from(in, 5) : DecoderWeights{};
    bool want = false;
    for (const Tensor& t : in) want = want || t.requires_grad();
    KernelResult r;
    Tensor total, reward_nll, obs_nll, kl;
    AT_DISPATCH_FLOATING_TYPES(in[0].scalar_type(), "vae_loss_kernel", [&] {
      r = compute<scalar_t>(in[0], reward, obs, args, want);
      const auto scalar = [&](double v) {
        return torch::full({}, narrow<scalar_t>(v), in[0].options().requires_grad(false));
      };
      total = scalar(r.total), reward_nll = scalar(r.reward_nll), obs_nll = scalar(r.obs_nll), kl = scalar(r.kl);
    });
    ctx->mark_non_differentiable({reward_nll, obs_nll, kl});
    ctx->saved_data["grads"] = r.grads;
    return {total, reward_nll, obs_nll, kl};
  }

  static variable_list backward(AutogradContext* ctx, variable_list grad_outputs) {
    std::vector<Tensor> grads = ctx->saved_data["grads"].toTensorVector();
    const Tensor& g = grad_outputs[0];
    // The training loop backpropagates the loss itself (upstream gradient 1): no scaling.
    if (!(g.numel() == 1 && g.item<double>() == 1.0))
      for (Tensor& t : grads) t = t * g;
    grads.push_back(Tensor());  // the non-tensor argument
    return grads;
  }
};

}  // namespace

bool vae_kernel_covers(const VAESettings& s) {
  return s.reward_likelihood != Likelihood::None &&
         (s.obs_likelihood == Likelihood::None || s.obs_likelihood == Likelihood::Categorical ||
          s.obs_likelihood == Likelihood::Gaussian);
}

VAELoss vae_loss_kernel(const torch::Tensor& bottleneck, const torch::Tensor& next, const PackedSteps& steps,
                        const torch::Tensor& eps, const VAESettings& settings, const DecoderWeights& reward,
                        const DecoderWeights& obs, bool reward_per_action) {
  if (!vae_kernel_covers(settings)) throw Error("vae_loss_kernel: these likelihoods are not covered");
  const int64_t K = steps.rows();
  if (bottleneck.dim() != 2 || bottleneck.size(0) != K || next.size(0) != K || eps.size(0) != K)
    throw Error("vae_loss_kernel: bottleneck, next and eps must have one row per packed step");
  if (obs.defined() != (settings.obs_likelihood != Likelihood::None))
    throw Error("vae_loss_kernel: an observation decoder exactly when observations are modelled");
  std::vector<Tensor> inputs{bottleneck.contiguous(), reward.w1, reward.b1, reward.w2, reward.b2};
  if (obs.defined()) inputs.insert(inputs.end(), {obs.w1, obs.b1, obs.w2, obs.b2});
  for (Tensor& t : inputs)
    if (!t.is_contiguous()) t = t.contiguous();
  const KernelArgs args{&steps, &settings, next.contiguous(), eps.contiguous(), reward_per_action};
  const variable_list out = VAELossFunction::apply(at::TensorList(inputs), args);
  VAELoss loss;
  loss.total = out[0];
  loss.reward_nll = out[1];
  loss.obs_nll = out[2];
  loss.kl = out[3];
  return loss;
}

}  // namespace metarl
