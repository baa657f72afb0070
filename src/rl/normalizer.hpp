// Running z-score statistics of observations (the paper's preprocessing):
// Welford/Chan updates in double precision, mergeable across collectors
// (edges), serialized with the model so a deployed actor normalizes exactly
// as in training. Torch-free.
//   z = clip((x - mean) / sqrt(var + eps), -clip, clip)
#pragma once

#include <cstdint>
#include <nlohmann/json.hpp>
#include <span>
#include <vector>

namespace coadm::rl {

class RunningNormalizer {
 public:
  explicit RunningNormalizer(size_t dim = 0, double clip = 5.0, double eps = 1e-8);
  size_t dim() const { return mean_.size(); }
  double count() const { return count_; }
  // Adds rows of a (rows x dim) batch.
  void update(std::span<const float> batch);
  // Chan's parallel combination with another normalizer's statistics.
  void merge(const RunningNormalizer& other);
  void normalize(std::span<const float> in, std::span<float> out) const;  // rows x dim
  const std::vector<double>& mean() const { return mean_; }
  std::vector<double> variance() const;

  nlohmann::json to_json() const;
  // Throws UserError when the JSON is malformed or its dimension differs from expect_dim (if > 0).
  static RunningNormalizer from_json(const nlohmann::json& j, size_t expect_dim = 0);

 private:
  void refresh();  // recomputes the float mean / inverse std used by normalize()

  double count_ = 0, clip_, eps_;
  std::vector<double> mean_, m2_;
  std::vector<float> mean_f_, inv_std_f_;
};

}  // namespace coadm::rl
