// The prediction network in libtorch (training; rl/predict/predictor_model.hpp
// has the formulas and the torch-free inference twin): graph convolutions over
// A_hat per frame, an LSTM over the window per node, a residual decoder over
// the constant-velocity prediction (the residual layer starts at zero, so an
// untrained network predicts constant velocity). Trained with the masked MSE
//   loss = sum_{b,q} m_bq |y_bq - target_bq|^2 / (6 sum_{b,q} m_bq)
// on recorded windows (rl/predict/graph.hpp's PredictionSamples).
#pragma once

#include <torch/torch.h>

#include <cstdint>
#include <istream>
#include <ostream>
#include <span>
#include <vector>

#include "core/rng.hpp"
#include "rl/predict/graph.hpp"
#include "rl/predict/online.hpp"
#include "rl/predict/predictor_model.hpp"

namespace coadm::rl::predict {

struct PredictorOutput {
  torch::Tensor prediction;  // (B, N, 6)
  torch::Tensor embedding;   // (B, N, L): the last LSTM state of every node
};

class PredictorNetImpl : public torch::nn::Module {
 public:
  explicit PredictorNetImpl(const PredictorShape& shape);
  // x (B, T, N, F), adj (B, T, N, N), mask (B, T, N).
  PredictorOutput forward(const torch::Tensor& x, const torch::Tensor& adj, const torch::Tensor& mask);
  const PredictorShape& shape() const { return shape_; }

 private:
  PredictorShape shape_;
  torch::nn::Linear gcn1_{nullptr}, gcn2_{nullptr}, dec_{nullptr};
  torch::nn::LSTM lstm_{nullptr};
};
TORCH_MODULE(PredictorNet);

// Masked mean squared error (formula above).
torch::Tensor masked_mse(const torch::Tensor& prediction, const torch::Tensor& target,
                         const torch::Tensor& mask);

// Copies the network's weights into the torch-free model (same shape).
void export_predictor_weights(PredictorNetImpl& net, PredictorModel& model);

// Tensors of the samples `index` of a PredictionSamples.
struct PredictorBatch {
  torch::Tensor x, adj, mask, target, target_mask, constant_velocity;
};
PredictorBatch make_batch(const PredictionSamples& samples, const std::vector<size_t>& index);

// Adam on the masked MSE (its own optimizer: the learner's other networks are
// not touched).
class PredictorTrainer {
 public:
  PredictorTrainer(const PredictorShape& shape, double learning_rate, uint64_t seed);
  PredictorNet& net() { return net_; }
  torch::optim::Adam& optimizer() { return opt_; }
  // One step on `batch` samples drawn uniformly from `samples`; the loss
  // before the step (and, when asked, the constant-velocity loss of the batch).
  double update(const PredictionSamples& samples, int batch, Rng& rng, double* cv_loss = nullptr);
  // Loss on every sample (no gradient), and that of the constant-velocity prediction.
  double loss(const PredictionSamples& samples);
  static double constant_velocity_loss(const PredictionSamples& samples);

 private:
  PredictorNet net_;
  torch::optim::Adam opt_;
};

}  // namespace coadm::rl::predict
