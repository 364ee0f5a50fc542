#include "agents/policy/acting_step.h"

#include <algorithm>

#include "agents/blas/gemm.h"
#include "core/error.h"

namespace metarl {

const float* ActingStep::Transposed::get() {
  if (source._version() != version || data.empty()) {
    const int64_t rows = source.size(0), cols = source.size(1);
    const float* w = source.data_ptr<float>();  // contiguous (the constructor checks)
    data.resize(static_cast<size_t>(rows * cols));
    constexpr int64_t kTile = 32;  // tiles: a plain loop's strided writes miss the cache at 256 units
    for (int64_t r0 = 0; r0 < rows; r0 += kTile)
      for (int64_t c0 = 0; c0 < cols; c0 += kTile)
        for (int64_t r = r0; r < std::min(rows, r0 + kTile); ++r)
          for (int64_t c = c0; c < std::min(cols, c0 + kTile); ++c)
            data[static_cast<size_t>(c * rows + r)] = w[r * cols + c];
    version = source._version();
  }
  return data.data();
}

void ActingStep::affine(const Matrix& in, Transposed& w, const torch::Tensor& b, Matrix& out) {
  out.resize(in.rows(), w.source.size(0));
  affine_rows<float>(in.rows(), w.source.size(0), w.source.size(1), in.data(), in.cols(), w.get(), b.data_ptr<float>(),
                     out.data(), out.cols());
}

ActingWeights acting_weights_of(torch::nn::Module& recurrent, bool gru, const torch::nn::Linear& bottleneck,
                                bool bottleneck_tanh, const torch::nn::Linear& hidden, const torch::nn::Linear& actor) {
  const auto params = recurrent.named_parameters(false);
  ActingWeights w;
  w.gru = gru;
  w.w_ih = params["weight_ih_l0"];
  w.w_hh = params["weight_hh_l0"];
  w.b_ih = params["bias_ih_l0"];
  w.b_hh = params["bias_hh_l0"];
  w.w_bottleneck = bottleneck->weight;
  w.b_bottleneck = bottleneck->bias;
  w.bottleneck_tanh = bottleneck_tanh;
  w.w_hidden = hidden->weight;
  w.b_hidden = hidden->bias;
  w.w_actor = actor->weight;
  w.b_actor = actor->bias;
  return w;
}

ActingStep::ActingStep(ActingWeights weights) : w_(std::move(weights)) {
  for (const torch::Tensor* t : {&w_.w_ih, &w_.w_hh, &w_.b_ih, &w_.b_hh, &w_.w_bottleneck, &w_.b_bottleneck,
                                 &w_.w_hidden, &w_.b_hidden, &w_.w_actor, &w_.b_actor})
    if (!t->defined() || t->scalar_type() != torch::kFloat || !t->is_contiguous() || t->device() != torch::kCPU)
      throw Error("ActingStep: every weight must be a contiguous float CPU tensor");
  for (const EmbeddingWeights& e : w_.embedding)
    if (!e.w.defined() || !e.w.is_contiguous() || !e.b.defined() || e.w.size(1) != e.width)
      throw Error("ActingStep: an embedding's weights do not match its stream");
  if (w_.w_ih.size(0) != (w_.gru ? 3 : 1) * w_.w_hh.size(1))
    throw Error("ActingStep: recurrent weights do not match the cell type");
  w_ih_.source = w_.w_ih;
  w_hh_.source = w_.w_hh;
  w_bottleneck_.source = w_.w_bottleneck;
  w_hidden_.source = w_.w_hidden;
  w_actor_.source = w_.w_actor;
  for (const EmbeddingWeights& e : w_.embedding) w_embedding_.push_back({e.w, {}, -1});
}

const ActingStep::Matrix& ActingStep::operator()(const Matrix& raw, Matrix& h) {
  const int64_t H = hidden_size();
  if (w_.reward_onehot.enabled()) {
    encoded_.resize(raw.rows(), w_.reward_onehot.output_dim(static_cast<int>(raw.cols())));
    w_.reward_onehot.encode_rows(raw.data(), raw.rows(), raw.cols(), encoded_.data(), encoded_.cols());
  }
  const Matrix& x = w_.reward_onehot.enabled() ? encoded_ : raw;
  if (w_.embedding.empty()) {
    affine(x, w_ih_, w_.b_ih, input_gates_);
  } else {
    const auto E = static_cast<int64_t>(w_.embedding.front().w.size(0));
    embedded_.resize(x.rows(), E * static_cast<int64_t>(w_.embedding.size()));
    for (size_t k = 0; k < w_.embedding.size(); ++k) {
      const EmbeddingWeights& e = w_.embedding[k];
      affine_rows<float>(x.rows(), E, e.width, x.data() + e.offset, x.cols(), w_embedding_[k].get(),
                         e.b.data_ptr<float>(), embedded_.data() + static_cast<int64_t>(k) * E, embedded_.cols());
    }
    embedded_ = embedded_.cwiseMax(0.0F);
    affine(embedded_, w_ih_, w_.b_ih, input_gates_);
  }
  affine(h, w_hh_, w_.b_hh, hidden_gates_);
  if (!w_.gru) {
    h = (input_gates_ + hidden_gates_).array().tanh().matrix();
  } else {
    // torch's GRU: r, z = sigmoid(.), n = tanh(x_n + r * h_n), h' = (1 - z) n + z h.
    // Into gates_ (r | z | n | W_hn h + b_hn): no temporaries, and the update reads them.
    // sigmoid(a) = (1 + tanh(a / 2)) / 2: Eigen's vectorized tanh costs less than exp and a division.
    const auto sigmoid = [](const auto& a) { return 0.5F + 0.5F * (0.5F * a).tanh(); };
    const int64_t m = x.rows();
    gates_.resize(m, 4 * H);
    auto r = gates_.leftCols(H).array();
    auto z = gates_.middleCols(H, H).array();
    auto n = gates_.middleCols(2 * H, H).array();
    gates_.rightCols(H) = hidden_gates_.rightCols(H);
    r = sigmoid(input_gates_.leftCols(H).array() + hidden_gates_.leftCols(H).array());
    z = sigmoid(input_gates_.middleCols(H, H).array() + hidden_gates_.middleCols(H, H).array());
    n = (input_gates_.rightCols(H).array() + r * hidden_gates_.rightCols(H).array()).tanh();
    h = ((1.0F - z) * n + z * h.array()).matrix();
  }
  affine(h, w_bottleneck_, w_.b_bottleneck, bottleneck_);
  if (w_.bottleneck_tanh) bottleneck_ = bottleneck_.array().tanh().matrix();
  if (w_.policy_obs_dim > 0) {
    policy_in_.resize(x.rows(), bottleneck_.cols() + w_.policy_obs_dim);
    policy_in_ << bottleneck_, raw.leftCols(w_.policy_obs_dim);
    affine(policy_in_, w_hidden_, w_.b_hidden, mlp_);
  } else {
    affine(bottleneck_, w_hidden_, w_.b_hidden, mlp_);
  }
  mlp_ = mlp_.array().tanh().matrix();
  affine(mlp_, w_actor_, w_.b_actor, out_);
  return out_;
}

}  // namespace metarl
