#include "sim/scenario.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "core/error.hpp"

namespace coadm::sim {

namespace {
WorldConfig cfg(ScenarioType t, AirframeType a = AirframeType::kMultirotor, int n = 30) {
  WorldConfig c = default_world_config(a, t);
  if (t != ScenarioType::kOpen) c.scenario.obstacles = n;
  return c;
}
// Min distance from the start/goal centres to any obstacle surface (3-D).
double clearance(const Scenario& s, const Vec3& p) {
  return s.field.nearest(p, 1e9).distance;
}
}  // namespace

TEST(Scenario, SameSeedSameScenarioOtherSeedDiffers) {
  for (auto t : {ScenarioType::kForest, ScenarioType::kMine, ScenarioType::kRuins}) {
    const WorldConfig c = cfg(t);
    const Scenario a = generate_scenario(c, 5), b = generate_scenario(c, 5), d = generate_scenario(c, 6);
    ASSERT_EQ(a.field.size(), b.field.size());
    bool differs = false;
    for (int i = 0; i < static_cast<int>(a.field.size()); ++i) {
      EXPECT_EQ(a.field.obstacle(i).bounds.lo, b.field.obstacle(i).bounds.lo);
      differs |= a.field.obstacle(i).bounds.lo != d.field.obstacle(i).bounds.lo;
    }
    EXPECT_TRUE(differs) << to_string(t);
  }
}

TEST(Scenario, CountsAndClearStartAndGoal) {
  for (auto a : {AirframeType::kMultirotor, AirframeType::kFixedWing}) {
    for (int n : {10, 30, 50}) {
      const WorldConfig c = cfg(ScenarioType::kForest, a, n);
      for (uint64_t seed = 0; seed < 5; ++seed) {
        const Scenario s = generate_scenario(c, seed);
        EXPECT_EQ(static_cast<int>(s.field.size()), n + 2);  // the trees, then the geofence's walls
        EXPECT_GE(clearance(s, s.start), s.clear_radius - 1e-9);
        EXPECT_GE(clearance(s, s.goal), s.clear_radius - 1e-9);
        // Every obstacle lies between the start and goal along the corridor.
        for (int i = 0; i < n; ++i) {
          const auto& b = s.field.obstacle(i).bounds;
          EXPECT_GE(b.hi.x(), 0.0);
          EXPECT_LE(b.lo.x(), c.scenario.length_m);
          EXPECT_LE(std::abs(0.5 * (b.lo.y() + b.hi.y())), 0.5 * c.scenario.width_m + 1e-9);
        }
      }
    }
  }
  for (auto t : {ScenarioType::kMine, ScenarioType::kRuins}) {
    const Scenario s = generate_scenario(cfg(t), 3);
    EXPECT_GE(clearance(s, s.start), s.clear_radius - 1e-9) << to_string(t);
    EXPECT_GE(clearance(s, s.goal), s.clear_radius - 1e-9) << to_string(t);
  }
  EXPECT_EQ(generate_scenario(cfg(ScenarioType::kOpen), 1).field.size(), 0u);
}

// The forest and the ruins are bounded beside their obstacles: two walls at
// |y| = geofence_m, clear of every obstacle; the mine has its own walls and
// the open field none; geofence_m: 0 leaves the flanks open.
TEST(Scenario, GeofenceWallsBoundTheFlightArea) {
  for (auto a : {AirframeType::kMultirotor, AirframeType::kFixedWing}) {
    for (auto t : {ScenarioType::kForest, ScenarioType::kRuins}) {
      WorldConfig c = cfg(t, a, 20);
      const Scenario s = generate_scenario(c, 4);
      const double g = 0.5 * c.scenario.width_m + c.scenario.max_radius_m + c.scenario.min_gap_m;
      EXPECT_DOUBLE_EQ(s.geofence_m, g);
      ASSERT_EQ(s.field.size(), 22u) << to_string(t);
      for (int w : {20, 21}) {
        const auto& b = s.field.obstacle(w).bounds;
        const double inner = std::min(std::abs(b.lo.y()), std::abs(b.hi.y()));
        EXPECT_NEAR(inner, g, 1e-9);
        EXPECT_LT(b.lo.x(), s.start.x() - s.clear_radius);
        EXPECT_GT(b.hi.x(), s.goal.x() + s.clear_radius);
        EXPECT_GT(b.hi.z(), c.airframe.max_altitude());
      }
      for (int i = 0; i < 20; ++i) {
        const auto& b = s.field.obstacle(i).bounds;
        EXPECT_LT(std::max(std::abs(b.lo.y()), std::abs(b.hi.y())), g) << i;
      }
      c.scenario.geofence_m = 0;
      const Scenario open = generate_scenario(c, 4);
      EXPECT_EQ(open.geofence_m, 0.0);
      EXPECT_EQ(open.field.size(), 20u);
    }
  }
  EXPECT_EQ(generate_scenario(cfg(ScenarioType::kMine), 1).geofence_m, 0.0);
  EXPECT_EQ(generate_scenario(cfg(ScenarioType::kOpen), 1).geofence_m, 0.0);
}

// The trees cannot be flown over: every trunk rises to the flight area's top
// (the geofence walls' height), above the airframe's maximum altitude. With
// tree_height: drawn the same seed places the same trunks, 1.6-2.4 times the
// flight altitude tall.
TEST(Scenario, TreesRiseToTheFlightAreasTop) {
  for (auto a : {AirframeType::kMultirotor, AirframeType::kFixedWing}) {
    WorldConfig c = cfg(ScenarioType::kForest, a, 20);
    const Scenario tall = generate_scenario(c, 9);
    c.scenario.tree_height = "drawn";
    const Scenario drawn = generate_scenario(c, 9);
    const auto &t = tall.field.cylinders(), &d = drawn.field.cylinders();
    ASSERT_EQ(t.size(), 20u);
    ASSERT_EQ(d.size(), t.size());
    const double top = c.airframe.max_altitude() + 2.0 * c.scenario.altitude_m;
    for (size_t i = 0; i < t.size(); ++i) {
      EXPECT_DOUBLE_EQ(t[i].height, top) << i;
      EXPECT_GT(t[i].height, c.airframe.max_altitude());
      EXPECT_EQ(t[i].base, d[i].base) << i;
      EXPECT_EQ(t[i].radius, d[i].radius) << i;
      EXPECT_GE(d[i].height, 1.6 * c.scenario.altitude_m) << i;
      EXPECT_LE(d[i].height, 2.4 * c.scenario.altitude_m) << i;
    }
    // As tall as the walls.
    EXPECT_GE(tall.field.obstacle(20).bounds.hi.z(), top - 1e-9);
  }
}

TEST(Scenario, MinimumGapBetweenTreesHolds) {
  const WorldConfig c = cfg(ScenarioType::kForest, AirframeType::kMultirotor, 50);
  const Scenario s = generate_scenario(c, 11);
  const auto& cyl = s.field.cylinders();
  for (size_t i = 0; i < cyl.size(); ++i) {
    for (size_t j = i + 1; j < cyl.size(); ++j) {
      const double gap = (cyl[i].base - cyl[j].base).head<2>().norm() - cyl[i].radius - cyl[j].radius;
      EXPECT_GE(gap, c.scenario.min_gap_m - 1e-9);
    }
  }
}

TEST(Scenario, DensityOverridesCountAndImpossibleRequestsFailClearly) {
  WorldConfig c = cfg(ScenarioType::kForest);
  c.scenario.density_per_1000m2 = 10;  // 80 x 30 m -> 24
  EXPECT_EQ(generate_scenario(c, 1).field.size(), 24u + 2u);  // and the geofence walls
  c.scenario.density_per_1000m2 = 0;
  c.scenario.obstacles = 5000;
  try {
    generate_scenario(c, 1);
    FAIL() << "no error";
  } catch (const UserError& e) {
    EXPECT_NE(std::string(e.what()).find("of 5000 obstacles"), std::string::npos) << e.what();
  }
}

TEST(Scenario, WaypointsEndWithGoal) {
  WorldConfig c = cfg(ScenarioType::kOpen);
  c.scenario.waypoints = {Vec3(20, 10, 10), Vec3(50, -10, 12)};
  const Scenario s = generate_scenario(c, 1);
  ASSERT_EQ(s.waypoints.size(), 3u);
  EXPECT_EQ(s.waypoints.back(), s.goal);
  EXPECT_EQ(s.waypoints[1], Vec3(50, -10, 12));
}

}  // namespace coadm::sim
