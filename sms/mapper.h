#pragma once
// The mapping functions of the state machine simulation (method §4.3): an MLP (ReLU; hidden
// 64-128-64 by default) fitted by Adam on mean squared error, with early stopping on a
// validation split. Inputs are standardized per dimension and targets centred and scaled by
// one common factor, so every problem starts at the same scale while the loss still weighs
// the target's dimensions as D_s does.
#include <torch/torch.h>

#include <Eigen/Dense>
#include <cstdint>
#include <vector>

namespace metarl {

struct MapperSettings {
  std::vector<int> hidden{64, 128, 64};
  double lr = 1e-3;
  int batch_size = 64;
  int max_epochs = 500;
  int patience = 10;  // epochs without a new best validation loss before stopping
  uint64_t seed = 1;  // initial weights and batch order
};

struct MapperFit {
  int epochs = 0;              // epochs run
  int best_epoch = 0;          // epoch whose weights were kept (1-based)
  double train_loss = 0;       // last epoch's mean, standardized units
  double validation_loss = 0;  // best, standardized units
};

class Mapper {
 public:
  explicit Mapper(MapperSettings settings) : settings_(std::move(settings)) {}
  // Rows [0, validation_begin) train, [validation_begin, rows) validate (whole episodes, so
  // the validation steps come from tasks the map has not seen).
  MapperFit fit(const Eigen::MatrixXf& x, const Eigen::MatrixXf& y, int validation_begin);
  Eigen::MatrixXf predict(const Eigen::MatrixXf& x) const;

 private:
  torch::Tensor standardize(const Eigen::MatrixXf& x) const;

  MapperSettings settings_;
  mutable torch::nn::Sequential net_{nullptr};  // forward is not const in LibTorch
  torch::Tensor x_mean_, x_scale_, y_mean_;
  double y_scale_ = 1;
};

// Row-major float copy of an Eigen matrix as a [rows, cols] tensor.
torch::Tensor to_tensor(const Eigen::MatrixXf& m);
Eigen::MatrixXf to_matrix(const torch::Tensor& t);

}  // namespace metarl
