#include "sms/mapper.h"

#include <cmath>
#include <limits>
#include <numeric>

#include "core/error.h"
#include "core/rng.h"

namespace metarl {

torch::Tensor to_tensor(const Eigen::MatrixXf& m) {
  using RowMajor = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
  RowMajor r = m;
  return torch::from_blob(r.data(), {r.rows(), r.cols()}).clone();
}

Eigen::MatrixXf to_matrix(const torch::Tensor& t) {
  using RowMajor = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
  const torch::Tensor c = t.to(torch::kFloat32).contiguous();
  return Eigen::Map<const RowMajor>(c.data_ptr<float>(), c.size(0), c.size(1));
}

torch::Tensor Mapper::standardize(const Eigen::MatrixXf& x) const { return (to_tensor(x) - x_mean_) / x_scale_; }

MapperFit Mapper::fit(const Eigen::MatrixXf& x, const Eigen::MatrixXf& y, int validation_begin) {
  const int64_t rows = x.rows();
  if (y.rows() != rows || rows == 0) throw Error("mapper: inputs and targets need the same, non-zero, row count");
  if (validation_begin < 1 || validation_begin >= rows)
    throw Error("mapper: the validation split must leave training and validation rows (split at " +
                std::to_string(validation_begin) + " of " + std::to_string(rows) + ")");
  net_ = torch::nn::Sequential();
  int64_t width = x.cols();
  for (int h : settings_.hidden) {
    net_->push_back(torch::nn::Linear(width, h));
    net_->push_back(torch::nn::ReLU());
    width = h;
  }
  net_->push_back(torch::nn::Linear(width, y.cols()));
  // LibTorch's default initialization (uniform in +-1/sqrt(fan_in) for weights and biases),
  // drawn from the mapper's own stream: LibTorch's global generator would make mappers fitted
  // side by side in threads depend on each other's timing.
  {
    torch::NoGradGuard no_grad;
    Rng init(settings_.seed, "sms_mapper_init", 0);
    int64_t fan_in = 1;  // a bias follows its layer's weight
    for (auto& p : net_->named_parameters()) {
      torch::Tensor& t = p.value();
      if (t.dim() == 2) fan_in = t.size(1);
      const double bound = 1.0 / std::sqrt(static_cast<double>(fan_in));
      std::vector<float> values(static_cast<size_t>(t.numel()));
      for (float& v : values) v = static_cast<float>(init.uniform(-bound, bound));
      t.copy_(torch::from_blob(values.data(), t.sizes()));
    }
  }

  const torch::Tensor x_all = to_tensor(x), y_all = to_tensor(y);
  for (const auto& [t, what] : {std::pair{&x_all, "inputs"}, {&y_all, "targets"}})
    if (!torch::isfinite(*t).all().item<bool>())
      throw Error(std::string("mapper: its ") + what + " are not all finite (a diverged model's states?)");
  const torch::Tensor x_train = x_all.slice(0, 0, validation_begin), y_train = y_all.slice(0, 0, validation_begin);
  x_mean_ = x_train.mean(0);
  // Constant inputs (a saturated unit, an unused entry) keep scale 1 instead of dividing by 0.
  const torch::Tensor x_std = x_train.std(0, /*unbiased=*/false);
  x_scale_ = torch::where(x_std > 1e-6, x_std, torch::ones_like(x_std));
  y_mean_ = y_train.mean(0);
  const double y_var = (y_train - y_mean_).pow(2).mean().item<double>();
  y_scale_ = y_var > 1e-12 ? std::sqrt(y_var) : 1.0;
  const torch::Tensor xs = (x_all - x_mean_) / x_scale_, ys = (y_all - y_mean_) / y_scale_;
  const torch::Tensor xt = xs.slice(0, 0, validation_begin), yt = ys.slice(0, 0, validation_begin);
  const torch::Tensor xv = xs.slice(0, validation_begin), yv = ys.slice(0, validation_begin);

  torch::optim::Adam opt(net_->parameters(), torch::optim::AdamOptions(settings_.lr));
  Rng rng(settings_.seed, "sms_mapper_batches", 0);
  std::vector<int64_t> order(validation_begin);
  std::iota(order.begin(), order.end(), 0);
  MapperFit fit;
  fit.validation_loss = std::numeric_limits<double>::infinity();
  std::vector<torch::Tensor> best;
  int since_best = 0;
  for (int epoch = 1; epoch <= settings_.max_epochs; ++epoch) {
    for (int64_t i = validation_begin - 1; i > 0; --i)
      std::swap(order[i], order[rng.below(static_cast<uint64_t>(i + 1))]);
    const torch::Tensor perm = torch::from_blob(order.data(), {validation_begin}, torch::kInt64);
    const torch::Tensor xe = xt.index_select(0, perm), ye = yt.index_select(0, perm);
    double sum = 0;
    int64_t batches = 0;
    net_->train();
    for (int64_t b = 0; b < validation_begin; b += settings_.batch_size) {
      const int64_t e = std::min<int64_t>(b + settings_.batch_size, validation_begin);
      opt.zero_grad();
      const torch::Tensor loss = torch::mse_loss(net_->forward(xe.slice(0, b, e)), ye.slice(0, b, e));
      loss.backward();
      opt.step();
      sum += loss.item<double>();
      ++batches;
    }
    fit.epochs = epoch;
    fit.train_loss = sum / static_cast<double>(batches);
    double val;
    {
      torch::NoGradGuard no_grad;
      net_->eval();
      val = torch::mse_loss(net_->forward(xv), yv).item<double>();
    }
    if (val < fit.validation_loss) {
      fit.validation_loss = val;
      fit.best_epoch = epoch;
      since_best = 0;
      best.clear();
      for (const auto& p : net_->parameters()) best.push_back(p.detach().clone());
    } else if (++since_best >= settings_.patience) {
      break;
    }
  }
  // A NaN validation loss is never "better": with no finite epoch there is no fit to keep.
  if (best.empty())
    throw Error("mapper: the validation loss was not finite in any of " + std::to_string(fit.epochs) +
                " epochs (train loss " + std::to_string(fit.train_loss) + "): nothing to map with");
  torch::NoGradGuard no_grad;
  const auto params = net_->parameters();
  for (size_t i = 0; i < params.size(); ++i) params[i].copy_(best[i]);
  return fit;
}

Eigen::MatrixXf Mapper::predict(const Eigen::MatrixXf& x) const {
  if (!net_) throw Error("mapper: predict before fit");
  torch::NoGradGuard no_grad;
  return to_matrix(net_->forward(standardize(x)) * y_scale_ + y_mean_);
}

}  // namespace metarl
