#include "sim/observation.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

namespace coadm::sim {

namespace {
using Eigen::Vector3d;
using L = ObsLayout;
}  // namespace

// A hand-made view of a UAV yawed 90 deg (nose along +y): every feature lands
// at its named offset, in the heading frame, with its scale.
TEST(Observation, LocalFeaturesAtTheirNamedOffsetsInTheHeadingFrame) {
  const WorldConfig c = default_world_config(AirframeType::kMultirotor, ScenarioType::kOpen);
  const ObsLayout l = ObsLayout::make(c.sensor, 7);
  const double vmax = c.airframe.max_speed(), wmax = c.airframe.max_angular_rate();
  LocalView v;
  v.time_s = 9.0;
  v.pos = {0, 0, 10};
  v.rpy = {0.1, -0.2, M_PI / 2};
  v.vel = {0, 2, 0};  // forward
  v.omega = {0, 0, 0.5 * wmax};
  v.goal = {0, 20, 12};  // 20 m ahead, 2 m up
  v.slot = {-3, 0, 10};  // 3 m to the left (world -x is heading +y)
  v.formation_heading = 0.0;
  const std::vector<NeighbourInfo> nbrs = {
      NeighbourInfo{1, Vector3d(0, 7.5, 0), Vector3d(-1, 0, 0), 0.0}};
  v.neighbours = nbrs;
  const std::vector<float> ranges(static_cast<size_t>(l.rays), 5.0f);
  v.ranges = ranges;
  std::vector<float> o(static_cast<size_t>(l.size), -9.0f);
  encode_local_observation(v, c, l, o);

  const double gd = std::hypot(20.0, 2.0);
  EXPECT_NEAR(o[L::kGoalDir + 0], 20.0 / gd, 1e-6);
  EXPECT_NEAR(o[L::kGoalDir + 1], 0.0, 1e-6);
  EXPECT_NEAR(o[L::kGoalDir + 2], 2.0 / gd, 1e-6);
  EXPECT_NEAR(o[L::kGoalDist], gd / c.scenario.length_m, 1e-6);
  EXPECT_NEAR(o[L::kSlotOffset + 0], 0.0, 1e-6);
  EXPECT_NEAR(o[L::kSlotOffset + 1], 3.0 / c.formation.spacing_m, 1e-6);  // left
  EXPECT_NEAR(o[L::kVelocity + 0], 2.0 / vmax, 1e-6);
  EXPECT_NEAR(o[L::kVelocity + 1], 0.0, 1e-6);
  EXPECT_FLOAT_EQ(o[L::kRoll], 0.1f);
  EXPECT_FLOAT_EQ(o[L::kPitch], -0.2f);
  EXPECT_NEAR(o[L::kYawSin], 1.0, 1e-6);
  EXPECT_NEAR(o[L::kYawCos], 0.0, 1e-6);
  EXPECT_NEAR(o[L::kBodyRates + 2], 0.5, 1e-6);
  EXPECT_NEAR(o[L::kAltitude], -2.0 / c.scenario.altitude_m, 1e-6);
  EXPECT_NEAR(o[L::kTime], 9.0 / c.episode.time_limit_s, 1e-6);
  // Neighbour 0: 7.5 m ahead, moving to the left at 1 m/s.
  const float* n0 = &o[static_cast<size_t>(l.neighbour_offset)];
  EXPECT_EQ(n0[L::kNbrPresent], 1.0f);
  EXPECT_NEAR(n0[L::kNbrRelPos + 0], 7.5 / c.comm.range_m, 1e-6);
  EXPECT_NEAR(n0[L::kNbrRelPos + 1], 0.0, 1e-6);
  EXPECT_NEAR(n0[L::kNbrRelVel + 1], 1.0 / vmax, 1e-6);
  // Absent neighbours are zeros; rays are fractions of the range.
  for (int q = 1; q < l.neighbours; ++q) {
    for (int k = 0; k < L::kNeighbourStride; ++k) {
      EXPECT_EQ(o[static_cast<size_t>(l.neighbour_offset + q * L::kNeighbourStride + k)], 0.0f);
    }
  }
  for (int r = 0; r < l.rays; ++r) {
    EXPECT_FLOAT_EQ(o[static_cast<size_t>(l.ray_offset + r)],
                    static_cast<float>(5.0 / c.sensor.range_m));
  }
  EXPECT_EQ(l.feature_names()[L::kSlotOffset], "slot.x");
  EXPECT_EQ(l.feature_names()[L::kTime], "time");
}

TEST(Observation, GlobalStateBlocksAtTheirNamedOffsets) {
  const WorldConfig c = default_world_config(AirframeType::kMultirotor, ScenarioType::kOpen);
  const ObsLayout l = ObsLayout::make(c.sensor, 2);
  std::vector<GlobalUavState> u(2);
  u[0].pos = {0, 0, 10};
  u[0].final_goal = {40, 0, 10};
  u[0].slot = {0, 3, 10};
  u[0].vel = {1, 0, 0};
  u[0].obstacle_sensed = true;
  u[0].obstacle_point = {0, -5, 10};
  u[0].flying = true;
  u[1].crashed = true;
  std::vector<float> g(static_cast<size_t>(l.global_size), -9.0f);
  encode_global_state(u, 45.0, c, l, g);
  EXPECT_EQ(l.global_size, 2 * L::kGlobalPerUav + 1);
  EXPECT_NEAR(g[L::kGGoalOffset + 0], 40.0 / c.scenario.length_m, 1e-6);
  EXPECT_NEAR(g[L::kGFormationError + 1], -3.0 / c.formation.spacing_m, 1e-6);
  EXPECT_NEAR(g[L::kGVelocity + 0], 1.0 / c.airframe.max_speed(), 1e-6);
  EXPECT_NEAR(g[L::kGObstacle + 1], -5.0 / c.sensor.range_m, 1e-6);
  EXPECT_EQ(g[L::kGStatus + 0], 1.0f);
  EXPECT_EQ(g[L::kGStatus + 2], 0.0f);
  EXPECT_EQ(g[L::kGlobalPerUav + L::kGStatus + 2], 1.0f);
  EXPECT_EQ(g[L::kGlobalPerUav + L::kGObstacle + 0], 0.0f);  // none sensed
  EXPECT_NEAR(g.back(), 45.0 / c.episode.time_limit_s, 1e-6);
}

}  // namespace coadm::sim
