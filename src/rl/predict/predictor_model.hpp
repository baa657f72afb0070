// The environment-information prediction network (the paper's Eq. 5, Fig. 3),
// torch-free: the inference twin of rl/nets/predictor_net.hpp, run by the
// edges, the evaluation harness and the onboard module (Eigen).
//
// For one window of T graph frames (rl/predict/graph.hpp: X_t in R^{N x F},
// A_hat_t, mask m_t) and per node:
//   encoder, each frame t (graph convolutions over A_hat, masked):
//     H1_t = relu(A_hat_t X_t W1^T + b1) * m_t           (N x G)
//     H2_t = relu(A_hat_t H1_t W2^T + b2) * m_t          (N x G)
//   temporal, one LSTM shared by all nodes over t = 1..T (torch's gate order
//   i, f, g, o; zero initial state):
//     [i f g o] = W_ih H2_t + b_ih + W_hh h + b_hh
//     c = sigmoid(f) c + sigmoid(i) tanh(g),  h = sigmoid(o) tanh(c)
//   decoder, a residual over the constant-velocity prediction:
//     y = (cv(X_T) + W_d h_T + b_d) * m_T                (N x 6)
//     cv(X_T) = [cv_gain * X_T[vel], 0, 0, 0],  cv_gain = speed_mps H dt / position_m
// y is the node's normalized displacement and velocity change H decisions
// ahead (graph.hpp's prediction target); h_T is the node's embedding.
// The network is equivariant in the node order: permuting the nodes of every
// frame (and A_hat accordingly) permutes the rows of y.
//
// Parameters, flat in torch's order: gcn1.weight (G x F), gcn1.bias,
// gcn2.weight (G x G), gcn2.bias, lstm.weight_ih_l0 (4L x G),
// lstm.weight_hh_l0 (4L x L), lstm.bias_ih_l0, lstm.bias_hh_l0,
// dec.weight (6 x L), dec.bias; matrices row-major out x in.
#pragma once

#include <Eigen/Core>
#include <nlohmann/json.hpp>
#include <span>
#include <vector>

#include "rl/predict/graph.hpp"

namespace coadm::rl::predict {

struct PredictorShape {
  GraphShape graph;
  int gcn_hidden = 32;   // G: wider is more expressive and slower (inference ~ G^2)
  int lstm_hidden = 32;  // L: the node embedding size
  int horizon = 1;       // H decisions ahead
  float cv_gain = 0.0f;  // speed_mps H dt / position_m (predictor_shape derives it)
  size_t parameter_count() const;
  bool operator==(const PredictorShape&) const = default;
};
nlohmann::json to_json(const PredictorShape& s);
PredictorShape predictor_shape_from_json(const nlohmann::json& j, const std::string& origin);

class PredictorModel {
 public:
  using RowMatrix = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

  PredictorModel() = default;
  explicit PredictorModel(const PredictorShape& shape);
  const PredictorShape& shape() const { return shape_; }
  void set_parameters(std::span<const float> flat);  // parameter_count() floats
  const std::vector<float>& parameters() const { return params_; }

  // B windows: x (B x T x N x F), adj (B x T x N x N), mask (B x T x N) ->
  // out (B x N x 6); embedding (B x N x L) when not empty.
  void forward(std::span<const float> x, std::span<const float> adj, std::span<const float> mask,
               std::span<float> out, std::span<float> embedding = {}) const;

 private:
  PredictorShape shape_;
  std::vector<float> params_;
  // Scratch (forward is logically const; not thread-safe per model).
  mutable RowMatrix z_, h1_, h2_, gates_, h_, c_, zt_;
};

// The windows of several UAVs' histories run through the model in one batch
// (the edges batch every UAV of every world; the onboard policy one at a
// time): add() the histories, run(), then read each row's prediction and
// node embeddings. Reuses its buffers: no allocation once grown.
class WindowBatch {
 public:
  explicit WindowBatch(const PredictorShape& shape);
  void clear() { rows_ = 0; }
  // Appends h's current window; returns its row.
  int add(const GraphHistory& h);
  int size() const { return rows_; }
  void run(const PredictorModel& model);
  // Row r's output (after run): N x kTargetSize prediction, L floats per node.
  std::span<const float> prediction(int row) const;
  std::span<const float> embedding(int row, int node) const;

 private:
  PredictorShape shape_;
  int rows_ = 0;
  std::vector<float> x_, adj_, mask_, out_, emb_;
};

}  // namespace coadm::rl::predict
