#include "rl/predict/predictor_model.hpp"

#include <cmath>

#include "core/error.hpp"

namespace coadm::rl::predict {

namespace {
using F = NodeFeature;

struct Offsets {
  size_t w1, b1, w2, b2, wih, whh, bih, bhh, wd, bd, end;
};

Offsets offsets_of(const PredictorShape& s) {
  const size_t f = F::kSize, g = static_cast<size_t>(s.gcn_hidden),
               l = static_cast<size_t>(s.lstm_hidden);
  Offsets o{};
  size_t at = 0;
  auto take = [&](size_t n) {
    const size_t here = at;
    at += n;
    return here;
  };
  o.w1 = take(g * f);
  o.b1 = take(g);
  o.w2 = take(g * g);
  o.b2 = take(g);
  o.wih = take(4 * l * g);
  o.whh = take(4 * l * l);
  o.bih = take(4 * l);
  o.bhh = take(4 * l);
  o.wd = take(kTargetSize * l);
  o.bd = take(kTargetSize);
  o.end = at;
  return o;
}

}  // namespace

size_t PredictorShape::parameter_count() const { return offsets_of(*this).end; }

nlohmann::json to_json(const PredictorShape& s) {
  return {{"uav_nodes", s.graph.uavs}, {"obstacle_nodes", s.graph.obstacles},
          {"window", s.graph.window},  {"gcn_hidden", s.gcn_hidden},
          {"lstm_hidden", s.lstm_hidden}, {"horizon", s.horizon},
          {"cv_gain", s.cv_gain},      {"node_features", F::kSize}};
}

PredictorShape predictor_shape_from_json(const nlohmann::json& j, const std::string& origin) {
  PredictorShape s;
  try {
    if (j.at("node_features").get<int>() != F::kSize) {
      throw UserError(origin + ": predictor node_features " + j.at("node_features").dump() +
                      " (this build reads " + std::to_string(F::kSize) + ")");
    }
    s.graph.uavs = j.at("uav_nodes").get<int>();
    s.graph.obstacles = j.at("obstacle_nodes").get<int>();
    s.graph.window = j.at("window").get<int>();
    s.gcn_hidden = j.at("gcn_hidden").get<int>();
    s.lstm_hidden = j.at("lstm_hidden").get<int>();
    s.horizon = j.at("horizon").get<int>();
    s.cv_gain = j.at("cv_gain").get<float>();
  } catch (const nlohmann::json::exception& e) {
    throw UserError(origin + ": predictor meta: " + e.what());
  }
  if (s.graph.uavs < 1 || s.graph.obstacles < 0 || s.graph.window < 1 || s.gcn_hidden < 1 ||
      s.lstm_hidden < 1 || s.horizon < 1) {
    throw UserError(origin + ": predictor meta has a non-positive size: " + j.dump());
  }
  return s;
}

PredictorModel::PredictorModel(const PredictorShape& shape)
    : shape_(shape), params_(shape.parameter_count(), 0.0f) {}

void PredictorModel::set_parameters(std::span<const float> flat) {
  COADM_CHECK(flat.size() == params_.size(), "predictor parameter count");
  params_.assign(flat.begin(), flat.end());
}

void PredictorModel::forward(std::span<const float> x, std::span<const float> adj,
                             std::span<const float> mask, std::span<float> out,
                             std::span<float> embedding) const {
  using Map = Eigen::Map<const RowMatrix>;
  using MapOut = Eigen::Map<RowMatrix>;
  using Vec = Eigen::Map<const Eigen::RowVectorXf>;
  const Eigen::Index T = shape_.graph.window, N = shape_.graph.nodes(), Fs = F::kSize,
                     G = shape_.gcn_hidden, L = shape_.lstm_hidden;
  const Eigen::Index frames_total = static_cast<Eigen::Index>(mask.size()) / N;
  const Eigen::Index B = frames_total / T;
  COADM_CHECK(B * T * N == static_cast<Eigen::Index>(mask.size()) &&
                  x.size() == static_cast<size_t>(B * T * N * Fs) &&
                  adj.size() == static_cast<size_t>(B * T * N * N) &&
                  out.size() == static_cast<size_t>(B * N * kTargetSize) &&
                  (embedding.empty() || embedding.size() == static_cast<size_t>(B * N * L)),
              "predictor input sizes");
  const Offsets o = offsets_of(shape_);
  const float* p = params_.data();
  const Eigen::Index rows = B * T * N;

  // Encoder: two graph convolutions per frame, Z = X W^T for all rows, then
  // A_hat Z per frame, bias, relu and the node mask.
  auto convolve = [&](const RowMatrix& z, const float* bias, RowMatrix& h) {
    h.resize(rows, G);
    const Vec b(bias, G);
    for (Eigen::Index f = 0; f < B * T; ++f) {
      const Map a(adj.data() + f * N * N, N, N);
      h.middleRows(f * N, N).noalias() = a * z.middleRows(f * N, N);
      for (Eigen::Index q = 0; q < N; ++q) {
        const float m = mask[static_cast<size_t>(f * N + q)];
        h.row(f * N + q) = ((h.row(f * N + q) + b).cwiseMax(0.0f)) * m;
      }
    }
  };
  const Map X(x.data(), rows, Fs);
  z_.noalias() = X * Map(p + o.w1, G, Fs).transpose();
  convolve(z_, p + o.b1, h1_);
  z_.noalias() = h1_ * Map(p + o.w2, G, G).transpose();
  convolve(z_, p + o.b2, h2_);

  // Temporal: input gates of every frame at once, then the recurrence.
  gates_.noalias() = h2_ * Map(p + o.wih, 4 * L, G).transpose();
  // Row by row: the bias sum is evaluated per coefficient (the same
  // arithmetic as rowwise() +=, which would allocate a temporary row).
  for (Eigen::Index r = 0; r < rows; ++r) gates_.row(r) += Vec(p + o.bih, 4 * L) + Vec(p + o.bhh, 4 * L);
  h_.setZero(B * N, L);
  c_.setZero(B * N, L);
  RowMatrix& z = zt_;
  z.resize(B * N, 4 * L);
  const Map Whh(p + o.whh, 4 * L, L);
  auto sigmoid = [](const auto& v) { return (1.0f + (-v).exp()).inverse(); };
  for (Eigen::Index t = 0; t < T; ++t) {
    // Frame t's input gates of every window (N rows each), plus h W_hh^T.
    for (Eigen::Index b = 0; b < B; ++b) z.middleRows(b * N, N) = gates_.middleRows((b * T + t) * N, N);
    z.noalias() += h_ * Whh.transpose();
    // Vectorized gate nonlinearities (Eigen's packet exp and tanh).
    const auto zi = z.leftCols(L).array(), zf = z.middleCols(L, L).array(),
               zg = z.middleCols(2 * L, L).array(), zo = z.rightCols(L).array();
    c_.array() = sigmoid(zf) * c_.array() + sigmoid(zi) * zg.tanh();
    h_.array() = sigmoid(zo) * c_.array().tanh();
  }

  // Decoder: a residual over the constant-velocity prediction, masked by the last frame.
  MapOut y(out.data(), B * N, kTargetSize);
  y.noalias() = h_ * Map(p + o.wd, kTargetSize, L).transpose();
  y.rowwise() += Vec(p + o.bd, kTargetSize);
  for (Eigen::Index b = 0; b < B; ++b) {
    for (Eigen::Index q = 0; q < N; ++q) {
      const Eigen::Index r = b * N + q;
      const Eigen::Index last = (b * T + T - 1) * N + q;
      for (int a = 0; a < 3; ++a) y(r, a) += shape_.cv_gain * X(last, F::kVel + a);
      y.row(r) *= mask[static_cast<size_t>(last)];
    }
  }
  if (!embedding.empty()) MapOut(embedding.data(), B * N, L) = h_;
}

WindowBatch::WindowBatch(const PredictorShape& shape) : shape_(shape) {}

int WindowBatch::add(const GraphHistory& h) {
  COADM_CHECK(h.shape() == shape_.graph, "WindowBatch: history of another graph shape");
  const size_t T = static_cast<size_t>(shape_.graph.window), N = static_cast<size_t>(shape_.graph.nodes());
  const size_t fx = T * shape_.graph.frame_floats(), fa = T * N * N, fm = T * N;
  const size_t r = static_cast<size_t>(rows_++);
  if (x_.size() < (r + 1) * fx) {
    x_.resize((r + 1) * fx);
    adj_.resize((r + 1) * fa);
    mask_.resize((r + 1) * fm);
  }
  h.window(std::span<float>(x_).subspan(r * fx, fx), std::span<float>(adj_).subspan(r * fa, fa),
           std::span<float>(mask_).subspan(r * fm, fm));
  return static_cast<int>(r);
}

void WindowBatch::run(const PredictorModel& model) {
  COADM_CHECK(model.shape() == shape_, "WindowBatch: model of another shape");
  if (rows_ == 0) return;
  const size_t B = static_cast<size_t>(rows_), T = static_cast<size_t>(shape_.graph.window),
               N = static_cast<size_t>(shape_.graph.nodes()), L = static_cast<size_t>(shape_.lstm_hidden);
  out_.resize(B * N * kTargetSize);
  emb_.resize(B * N * L);
  model.forward(std::span<const float>(x_).first(B * T * shape_.graph.frame_floats()),
                std::span<const float>(adj_).first(B * T * N * N),
                std::span<const float>(mask_).first(B * T * N), out_, emb_);
}

std::span<const float> WindowBatch::prediction(int row) const {
  const size_t n = static_cast<size_t>(shape_.graph.nodes()) * kTargetSize;
  return std::span<const float>(out_).subspan(static_cast<size_t>(row) * n, n);
}

std::span<const float> WindowBatch::embedding(int row, int node) const {
  const size_t L = static_cast<size_t>(shape_.lstm_hidden);
  return std::span<const float>(emb_).subspan(
      (static_cast<size_t>(row) * static_cast<size_t>(shape_.graph.nodes()) + static_cast<size_t>(node)) * L, L);
}

}  // namespace coadm::rl::predict
