#include "rl/normalizer.hpp"

#include <algorithm>
#include <cmath>
#include <fmt/format.h>

#include "core/error.hpp"

namespace coadm::rl {

RunningNormalizer::RunningNormalizer(size_t dim, double clip, double eps)
    : clip_(clip), eps_(eps), mean_(dim, 0.0), m2_(dim, 0.0) {
  refresh();
}

void RunningNormalizer::refresh() {
  const std::vector<double> var = variance();
  mean_f_.resize(dim());
  inv_std_f_.resize(dim());
  for (size_t k = 0; k < dim(); ++k) {
    mean_f_[k] = static_cast<float>(mean_[k]);
    inv_std_f_[k] = static_cast<float>(1.0 / std::sqrt(var[k] + eps_));
  }
}

void RunningNormalizer::update(std::span<const float> batch) {
  const size_t d = dim();
  COADM_CHECK(d > 0 && batch.size() % d == 0, "normalizer batch is not rows x dim");
  for (size_t r = 0; r < batch.size() / d; ++r) {
    count_ += 1.0;
    for (size_t k = 0; k < d; ++k) {
      const double x = batch[r * d + k];
      const double delta = x - mean_[k];
      mean_[k] += delta / count_;
      m2_[k] += delta * (x - mean_[k]);
    }
  }
  refresh();
}

void RunningNormalizer::merge(const RunningNormalizer& o) {
  COADM_CHECK(o.dim() == dim(), "merging normalizers of different dimension");
  if (o.count_ == 0) return;
  const double n = count_ + o.count_;
  for (size_t k = 0; k < dim(); ++k) {
    const double delta = o.mean_[k] - mean_[k];
    mean_[k] += delta * o.count_ / n;
    m2_[k] += o.m2_[k] + delta * delta * count_ * o.count_ / n;
  }
  count_ = n;
  refresh();
}

std::vector<double> RunningNormalizer::variance() const {
  std::vector<double> v(dim(), 1.0);
  if (count_ > 1) {
    for (size_t k = 0; k < dim(); ++k) v[k] = m2_[k] / count_;
  }
  return v;
}

void RunningNormalizer::normalize(std::span<const float> in, std::span<float> out) const {
  const size_t d = dim();
  COADM_CHECK(in.size() == out.size() && in.size() % d == 0, "normalize: size mismatch");
  const auto c = static_cast<float>(clip_);
  for (size_t r = 0; r < in.size(); r += d) {
    for (size_t k = 0; k < d; ++k) {
      out[r + k] = std::clamp((in[r + k] - mean_f_[k]) * inv_std_f_[k], -c, c);
    }
  }
}

nlohmann::json RunningNormalizer::to_json() const {
  return {{"count", count_}, {"clip", clip_}, {"eps", eps_}, {"mean", mean_}, {"m2", m2_}};
}

RunningNormalizer RunningNormalizer::from_json(const nlohmann::json& j, size_t expect_dim) {
  try {
    RunningNormalizer n(0, j.at("clip").get<double>(), j.at("eps").get<double>());
    n.count_ = j.at("count").get<double>();
    n.mean_ = j.at("mean").get<std::vector<double>>();
    n.m2_ = j.at("m2").get<std::vector<double>>();
    if (n.mean_.size() != n.m2_.size()) throw UserError("normalizer: mean and m2 sizes differ");
    if (expect_dim > 0 && n.dim() != expect_dim) {
      throw UserError(fmt::format("normalizer has dimension {}, the observation has {}", n.dim(), expect_dim));
    }
    n.refresh();
    return n;
  } catch (const nlohmann::json::exception& e) {
    throw UserError(std::string("normalizer statistics malformed: ") + e.what());
  }
}

}  // namespace coadm::rl
