#include "sim/formation.hpp"

#include <gtest/gtest.h>

#include <cmath>

namespace coadm::sim {

TEST(Formation, HexagonHasCentreAndSixOnCircle) {
  FormationConfig f;
  f.spacing_m = 3.0;
  const auto s = formation_slots(f, 7);
  ASSERT_EQ(s.size(), 7u);
  EXPECT_NEAR(s[0].norm(), 0.0, 1e-12);
  for (int k = 1; k < 7; ++k) {
    EXPECT_NEAR(s[k].norm(), 3.0, 1e-12);
    EXPECT_NEAR((s[k] - s[k % 6 + 1]).norm(), 3.0, 1e-12);  // regular hexagon
  }
  EXPECT_NEAR(formation_radius(s), 3.0, 1e-12);
}

TEST(Formation, OtherShapesAreCentredWithSpacing) {
  for (auto shape : {FormationShape::kLine, FormationShape::kV, FormationShape::kGrid}) {
    FormationConfig f;
    f.shape = shape;
    f.spacing_m = 2.0;
    const auto s = formation_slots(f, 7);
    ASSERT_EQ(s.size(), 7u);
    Eigen::Vector3d mean = Eigen::Vector3d::Zero();
    double min_d = 1e9;
    for (size_t i = 0; i < s.size(); ++i) {
      mean += s[i];
      for (size_t j = i + 1; j < s.size(); ++j) min_d = std::min(min_d, (s[i] - s[j]).norm());
    }
    EXPECT_NEAR(mean.norm(), 0.0, 1e-9) << to_string(shape);
    EXPECT_NEAR(min_d, 2.0, 1e-9) << to_string(shape);
  }
}

TEST(Formation, RotationKeepsDistances) {
  FormationConfig f;
  const auto s = formation_slots(f, 7);
  const auto r = rotate_slots(s, 0.7);
  EXPECT_NEAR((r[1] - r[4]).norm(), (s[1] - s[4]).norm(), 1e-12);
  EXPECT_NEAR(std::atan2(r[1].y(), r[1].x()), 0.7, 1e-12);
}

}  // namespace coadm::sim
