#include "rl/normalizer.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "core/error.hpp"
#include "core/rng.hpp"

namespace coadm::rl {

TEST(Normalizer, MatchesBatchStatisticsAndMergesExactly) {
  Rng rng(5);
  std::vector<float> a, b;
  for (int r = 0; r < 1000; ++r) {
    a.push_back(static_cast<float>(rng.normal(3.0, 2.0)));
    a.push_back(static_cast<float>(rng.normal(-1.0, 0.1)));
  }
  for (int r = 0; r < 500; ++r) {
    b.push_back(static_cast<float>(rng.normal(5.0, 1.0)));
    b.push_back(static_cast<float>(rng.normal(-1.0, 0.1)));
  }
  RunningNormalizer na(2), nb(2), all(2);
  na.update(a);
  nb.update(b);
  all.update(a);
  all.update(b);
  na.merge(nb);  // two edges combined = one that saw everything
  EXPECT_EQ(na.count(), 1500.0);
  for (size_t k = 0; k < 2; ++k) {
    EXPECT_NEAR(na.mean()[k], all.mean()[k], 1e-9);
    EXPECT_NEAR(na.variance()[k], all.variance()[k], 1e-9);
  }
  // Against the two-pass formula.
  double m = 0, v = 0;
  for (size_t r = 0; r < a.size() / 2; ++r) m += a[2 * r];
  m /= 1000;
  for (size_t r = 0; r < a.size() / 2; ++r) v += (a[2 * r] - m) * (a[2 * r] - m);
  v /= 1000;
  RunningNormalizer only_a(2);
  only_a.update(a);
  EXPECT_NEAR(only_a.mean()[0], m, 1e-9);
  EXPECT_NEAR(only_a.variance()[0], v, 1e-9);
  // Normalized data has ~zero mean and unit variance; outliers are clipped.
  std::vector<float> z(a.size());
  only_a.normalize(a, z);
  double zm = 0;
  for (size_t r = 0; r < z.size() / 2; ++r) zm += z[2 * r];
  EXPECT_NEAR(zm / 1000, 0.0, 1e-3);
  std::vector<float> big = {1e6f, 0.0f}, out(2);
  only_a.normalize(big, out);
  EXPECT_FLOAT_EQ(out[0], 5.0f);
}

TEST(Normalizer, JsonRoundTripAndDimensionCheck) {
  RunningNormalizer n(3);
  n.update(std::vector<float>{1, 2, 3, 4, 5, 6});
  const RunningNormalizer r = RunningNormalizer::from_json(n.to_json(), 3);
  EXPECT_EQ(r.mean(), n.mean());
  EXPECT_EQ(r.variance(), n.variance());
  EXPECT_THROW(RunningNormalizer::from_json(n.to_json(), 4), UserError);
  EXPECT_THROW(RunningNormalizer::from_json(nlohmann::json{{"mean", 1}}), UserError);
}

}  // namespace coadm::rl
