#include "rl/nets/predictor_net.hpp"

#include <algorithm>
#include <limits>
#include <sstream>
#include <string>

#include "core/error.hpp"

namespace coadm::rl::predict {

namespace TF = torch::nn::functional;

PredictorNetImpl::PredictorNetImpl(const PredictorShape& shape) : shape_(shape) {
  gcn1_ = register_module("gcn1", torch::nn::Linear(NodeFeature::kSize, shape.gcn_hidden));
  gcn2_ = register_module("gcn2", torch::nn::Linear(shape.gcn_hidden, shape.gcn_hidden));
  lstm_ = register_module(
      "lstm", torch::nn::LSTM(torch::nn::LSTMOptions(shape.gcn_hidden, shape.lstm_hidden).batch_first(true)));
  dec_ = register_module("dec", torch::nn::Linear(shape.lstm_hidden, kTargetSize));
  // The residual starts at zero: an untrained predictor is the constant-velocity
  // one (its output feeds rewards from the first decision on).
  torch::NoGradGuard g;
  dec_->weight.zero_();
  dec_->bias.zero_();
}

PredictorOutput PredictorNetImpl::forward(const torch::Tensor& x, const torch::Tensor& adj,
                                          const torch::Tensor& mask) {
  const int64_t B = x.size(0), T = x.size(1), N = x.size(2);
  const torch::Tensor m = mask.unsqueeze(-1);  // (B, T, N, 1)
  // Encoder: relu(A_hat X W^T + b), masked, twice.
  auto conv = [&](const torch::Tensor& h, torch::nn::Linear& lin) {
    return torch::relu(torch::matmul(adj, TF::linear(h, lin->weight)) + lin->bias) * m;
  };
  const torch::Tensor h2 = conv(conv(x, gcn1_), gcn2_);  // (B, T, N, G)
  // Temporal: one LSTM per node over the window.
  const torch::Tensor seq = h2.permute({0, 2, 1, 3}).reshape({B * N, T, shape_.gcn_hidden});
  const auto [out, state] = lstm_->forward(seq);
  const torch::Tensor last = std::get<0>(state).squeeze(0).view({B, N, shape_.lstm_hidden});
  // Decoder: residual over the constant-velocity prediction, masked by the last frame.
  const torch::Tensor x_last = x.select(1, T - 1);  // (B, N, F)
  const torch::Tensor cv = torch::cat(
      {shape_.cv_gain * x_last.slice(2, NodeFeature::kVel, NodeFeature::kVel + 3),
       torch::zeros({B, N, 3}, x.options())},
      2);
  const torch::Tensor y = (cv + dec_->forward(last)) * mask.select(1, T - 1).unsqueeze(-1);
  return {y, last};
}

torch::Tensor masked_mse(const torch::Tensor& prediction, const torch::Tensor& target,
                         const torch::Tensor& mask) {
  const torch::Tensor m = mask.unsqueeze(-1);
  const torch::Tensor se = ((prediction - target).pow(2) * m).sum();
  return se / (mask.sum() * kTargetSize).clamp_min(1.0);
}

void export_predictor_weights(PredictorNetImpl& net, PredictorModel& model) {
  torch::NoGradGuard g;
  COADM_CHECK(net.shape() == model.shape(), "predictor shapes differ");
  const auto named = net.named_parameters();
  std::vector<float> flat;
  flat.reserve(model.shape().parameter_count());
  for (const char* name : {"gcn1.weight", "gcn1.bias", "gcn2.weight", "gcn2.bias",
                           "lstm.weight_ih_l0", "lstm.weight_hh_l0", "lstm.bias_ih_l0",
                           "lstm.bias_hh_l0", "dec.weight", "dec.bias"}) {
    const torch::Tensor t = named[name].detach().to(torch::kCPU).to(torch::kFloat32).contiguous();
    flat.insert(flat.end(), t.data_ptr<float>(), t.data_ptr<float>() + t.numel());
  }
  model.set_parameters(flat);
}

PredictorBatch make_batch(const PredictionSamples& s, const std::vector<size_t>& index) {
  const int64_t B = static_cast<int64_t>(index.size()), T = s.shape.window, N = s.shape.nodes();
  PredictorBatch b;
  b.x = torch::empty({B, T, N, NodeFeature::kSize});
  b.adj = torch::empty({B, T, N, N});
  b.mask = torch::empty({B, T, N});
  b.target = torch::empty({B, N, kTargetSize});
  b.target_mask = torch::empty({B, N});
  b.constant_velocity = torch::empty({B, N, kTargetSize});
  // Sample i's block of each field into row r of its tensor.
  auto put = [](torch::Tensor& t, const std::vector<float>& v, size_t i, size_t r, size_t size) {
    std::copy_n(v.data() + i * size, size, t.data_ptr<float>() + r * size);
  };
  for (size_t r = 0; r < index.size(); ++r) {
    const size_t i = index[r];
    COADM_CHECK(i < s.count, "sample index");
    put(b.x, s.x, i, r, s.x_size());
    put(b.adj, s.adj, i, r, s.adj_size());
    put(b.mask, s.mask, i, r, s.mask_size());
    put(b.target, s.target, i, r, s.target_size());
    put(b.target_mask, s.target_mask, i, r, static_cast<size_t>(N));
    put(b.constant_velocity, s.constant_velocity, i, r, s.target_size());
  }
  return b;
}

PredictorTrainer::PredictorTrainer(const PredictorShape& shape, double learning_rate, uint64_t seed)
    : net_([&] {
        torch::manual_seed(seed);
        return PredictorNet(shape);
      }()),
      opt_(net_->parameters(), torch::optim::AdamOptions(learning_rate)) {}

double PredictorTrainer::update(const PredictionSamples& samples, int batch, Rng& rng, double* cv_loss) {
  COADM_CHECK(samples.count > 0 && batch > 0, "predictor update needs samples");
  std::vector<size_t> index(static_cast<size_t>(batch));
  for (size_t& i : index) i = rng.below(samples.count);
  const PredictorBatch b = make_batch(samples, index);
  net_->train();
  const torch::Tensor loss = masked_mse(net_->forward(b.x, b.adj, b.mask).prediction, b.target,
                                        b.target_mask);
  opt_.zero_grad();
  loss.backward();
  opt_.step();
  if (cv_loss) *cv_loss = masked_mse(b.constant_velocity, b.target, b.target_mask).item<double>();
  return loss.item<double>();
}

double PredictorTrainer::loss(const PredictionSamples& samples) {
  torch::NoGradGuard g;
  net_->eval();
  double se = 0.0, n = 0.0;
  const size_t chunk = 256;
  for (size_t at = 0; at < samples.count; at += chunk) {
    std::vector<size_t> index;
    for (size_t i = at; i < std::min(samples.count, at + chunk); ++i) index.push_back(i);
    const PredictorBatch b = make_batch(samples, index);
    const double m = b.target_mask.sum().item<double>();
    se += masked_mse(net_->forward(b.x, b.adj, b.mask).prediction, b.target, b.target_mask)
              .item<double>() * m;
    n += m;
  }
  return n > 0 ? se / n : 0.0;
}

double PredictorTrainer::constant_velocity_loss(const PredictionSamples& s) {
  double se = 0.0, n = 0.0;
  const size_t N = static_cast<size_t>(s.shape.nodes());
  for (size_t i = 0; i < s.count; ++i) {
    for (size_t q = 0; q < N; ++q) {
      if (s.target_mask[i * N + q] <= 0.0f) continue;
      for (int a = 0; a < kTargetSize; ++a) {
        const size_t k = i * s.target_size() + q * kTargetSize + static_cast<size_t>(a);
        const double d = s.constant_velocity[k] - s.target[k];
        se += d * d;
      }
      n += kTargetSize;
    }
  }
  return n > 0 ? se / n : 0.0;
}

struct OnlinePredictor::Impl {
  Impl(const PredictorShape& shape, const GraphScale& scale, double lr, uint64_t seed)
      : scale(scale), trainer(shape, lr, seed) {}
  GraphScale scale;
  PredictionSamples samples;
  PredictorTrainer trainer;
  uint64_t steps = 0;
};

OnlinePredictor::OnlinePredictor(const PredictorShape& shape, const GraphScale& scale,
                                 double learning_rate, size_t capacity, uint64_t seed)
    : impl_(std::make_unique<Impl>(shape, scale, learning_rate, seed)) {
  COADM_CHECK(capacity > 0, "predictor buffer capacity");
  impl_->samples.shape = shape.graph;
  impl_->samples.horizon = shape.horizon;
  impl_->samples.capacity = capacity;
}

OnlinePredictor::~OnlinePredictor() = default;

const PredictorShape& OnlinePredictor::shape() const { return impl_->trainer.net()->shape(); }
const GraphScale& OnlinePredictor::scale() const { return impl_->scale; }
const PredictionSamples& OnlinePredictor::samples() const { return impl_->samples; }
uint64_t OnlinePredictor::steps() const { return impl_->steps; }

void OnlinePredictor::add_episode(std::span<const GraphFrame> frames, int first) {
  impl_->samples.add_episode(frames, impl_->scale, first);
}

PredictorStep OnlinePredictor::update(int batch, Rng& rng) {
  PredictorStep s;
  if (impl_->samples.count < static_cast<size_t>(batch)) {
    s.loss = s.constant_velocity_loss = std::numeric_limits<double>::quiet_NaN();
    return s;
  }
  s.loss = impl_->trainer.update(impl_->samples, batch, rng, &s.constant_velocity_loss);
  ++impl_->steps;
  return s;
}

PredictorModel OnlinePredictor::model() const {
  PredictorModel m(impl_->trainer.net()->shape());
  export_predictor_weights(*impl_->trainer.net(), m);
  return m;
}

namespace {
// A torch archive as a length-prefixed blob (two archives share one stream).
void put_blob(std::ostream& out, const std::string& bytes) {
  const uint64_t n = bytes.size();
  out.write(reinterpret_cast<const char*>(&n), sizeof n);
  out.write(bytes.data(), static_cast<std::streamsize>(n));
}
std::string get_blob(std::istream& in) {
  uint64_t n = 0;
  in.read(reinterpret_cast<char*>(&n), sizeof n);
  if (!in || n > (uint64_t{1} << 34)) throw UserError("predictor checkpoint: truncated or damaged");
  std::string bytes(n, '\0');
  in.read(bytes.data(), static_cast<std::streamsize>(n));
  if (!in) throw UserError("predictor checkpoint: truncated");
  return bytes;
}
}  // namespace

void OnlinePredictor::save(std::ostream& out) const {
  torch::serialize::OutputArchive net, opt;
  impl_->trainer.net()->save(net);
  impl_->trainer.optimizer().save(opt);
  std::ostringstream a, b;
  net.save_to(a);
  opt.save_to(b);
  put_blob(out, a.str());
  put_blob(out, b.str());
}

void OnlinePredictor::load(std::istream& in) {
  std::istringstream a(get_blob(in)), b(get_blob(in));
  try {
    torch::serialize::InputArchive net, opt;
    net.load_from(a);
    impl_->trainer.net()->load(net);
    opt.load_from(b);
    impl_->trainer.optimizer().load(opt);
  } catch (const c10::Error& e) {
    throw UserError(std::string("predictor checkpoint: ") + e.what_without_backtrace());
  }
}

}  // namespace coadm::rl::predict
