#include "planners/pico.hpp"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <utility>
#include <vector>

#include "core/error.hpp"
#include "planner_test_util.hpp"
#include "sim/formation.hpp"

namespace coadm::planners {
namespace {

using Eigen::Vector3d;
using sim::AirframeType;

std::string label(AirframeType a) {
  return sim::to_string(a);
}

class PicoFlight : public ::testing::TestWithParam<AirframeType> {};

// All seven reach their goal slots in the open, without a crash.
TEST_P(PicoFlight, OpenWorldAllReachGoal) {
  PicoPolicy policy;
  const auto o = testing::fly(testing::open_world(GetParam()), policy);
  testing::expect_all_reach_goal(o, "pico open " + label(GetParam()));
  EXPECT_EQ(policy.solver_failures(), 0);
}

// A cylinder across the straight line half way: the formation deforms around it.
TEST_P(PicoFlight, SingleObstacleAllReachGoal) {
  PicoPolicy policy;
  const auto o = testing::fly(testing::single_obstacle_world(GetParam()), policy);
  testing::expect_all_reach_goal(o, "pico single obstacle " + label(GetParam()));
  EXPECT_GT(o.min_obstacle_clearance, 0.0);
  EXPECT_LT(o.min_obstacle_clearance, 1e8) << "the obstacle was never near: the scene is wrong";
}

// Same seed, same rollout: the planner is deterministic (no wall-clock cap).
TEST_P(PicoFlight, Deterministic) {
  const sim::WorldConfig c = testing::single_obstacle_world(GetParam());
  PicoPolicy a, b;
  const auto oa = testing::fly(c, a), ob = testing::fly(c, b);
  EXPECT_EQ(oa.stats.decisions, ob.stats.decisions);
  EXPECT_EQ(oa.min_obstacle_clearance, ob.min_obstacle_clearance);
  EXPECT_EQ(a.evaluations(), b.evaluations());
}

// The analytic gradient of the objective matches central finite differences
// at a plan away from the optimum, with neighbours and an obstacle in play.
TEST_P(PicoFlight, ObjectiveGradientMatchesFiniteDifferences) {
  const sim::WorldConfig c = testing::single_obstacle_world(GetParam());
  sim::World w(c, 1);
  w.reset(1);
  PicoPolicy policy;
  policy.configure(w.policy_spec());
  // Fly until the obstacle is within the horizon of UAV 0.
  std::vector<float> actions(7 * sim::kActionDim), rec;
  for (int step = 0; step < 2000 && !w.episode_over(); ++step) {
    const sim::LocalView& v = w.observation(0).view;
    if (!v.sensed_obstacles.empty() &&
        v.field->distance(v.sensed_obstacles[0], v.pos) < 0.6 * v.sensing_range) {
      break;
    }
    for (int i = 0; i < 7; ++i) {
      policy.act(w.observation(i), rec, std::span<float>(actions.data() + 4 * i, 4));
    }
    w.step(actions);
  }
  const sim::LocalView& v = w.observation(0).view;
  ASSERT_FALSE(v.sensed_obstacles.empty());
  ASSERT_GE(v.neighbours.size(), 2u);
  const int n = policy.plan_size();
  std::vector<double> x(static_cast<size_t>(n)), g(static_cast<size_t>(n)), none;
  const bool fw = GetParam() == AirframeType::kFixedWing;
  for (int k = 0; k < n / 3; ++k) {
    // A plan that heads into the obstacle and swerves: every term is active.
    x[static_cast<size_t>(3 * k)] = fw ? 0.2 * std::sin(k) : 3.5 + 0.3 * std::sin(k);
    x[static_cast<size_t>(3 * k + 1)] = fw ? 7.0 + 0.5 * std::cos(k) : 0.4 * std::cos(k);
    x[static_cast<size_t>(3 * k + 2)] = 0.1 * std::sin(2.0 * k);
  }
  const double f = policy.evaluate_plan(v, x, g);
  EXPECT_GT(f, 0.0);
  double gnorm = 0.0;
  for (int i = 0; i < n; ++i) {
    std::vector<double> xp = x, xm = x;
    const double h = 1e-6;
    xp[static_cast<size_t>(i)] += h;
    xm[static_cast<size_t>(i)] -= h;
    const double fd =
        (policy.evaluate_plan(v, xp, none) - policy.evaluate_plan(v, xm, none)) / (2 * h);
    EXPECT_NEAR(g[static_cast<size_t>(i)], fd, 1e-5 + 1e-4 * std::abs(fd)) << "variable " << i;
    gnorm += fd * fd;
  }
  EXPECT_GT(gnorm, 1e-6) << "a flat objective cannot test the gradient";
}

// The formation term does its job: flying around the obstacle, the swarm's
// shape (formation_similarity_cost of all flying UAVs against the offsets,
// averaged over the flight) stays closer to the desired one than without it.
double mean_shape_error(const sim::WorldConfig& c, PicoPolicy& policy) {
  sim::World w(c, 1);
  w.reset(1);
  policy.configure(w.policy_spec());
  double sum = 0.0;
  int n = 0;
  std::vector<Vector3d> actual, desired;
  sim::rollout(w, policy, INT64_MAX, [&](const sim::World& ww) {
    actual.clear();
    desired.clear();
    for (int i = 0; i < ww.n_uav(); ++i) {
      if (ww.state().status[static_cast<size_t>(i)] != sim::UavStatus::kFlying) continue;
      actual.push_back(ww.state().pos[static_cast<size_t>(i)]);
      desired.push_back(ww.offsets()[static_cast<size_t>(i)]);
    }
    if (actual.size() < 3) return;
    sum += formation_similarity_cost(actual, desired);
    ++n;
  });
  EXPECT_EQ(w.episode_end(), sim::EpisodeEnd::kSuccess);
  return n > 0 ? sum / n : 0.0;
}

TEST_P(PicoFlight, FormationTermKeepsTheShapeAroundAnObstacle) {
  const sim::WorldConfig c = testing::single_obstacle_world(GetParam());
  PicoPolicy with;
  PicoParams p;
  p.w_formation = 0.0;
  PicoPolicy without(p);
  const double f_with = mean_shape_error(c, with), f_without = mean_shape_error(c, without);
  EXPECT_GT(f_without, 0.0);
  EXPECT_LT(f_with, 0.6 * f_without) << "with " << f_with << ", without " << f_without;
}

INSTANTIATE_TEST_SUITE_P(BothAirframes, PicoFlight,
                         ::testing::Values(AirframeType::kMultirotor, AirframeType::kFixedWing),
                         [](const auto& info) { return label(info.param); });

// ---- Formation similarity --------------------------------------------------

std::vector<Vector3d> hexagon() {
  sim::FormationConfig f;
  f.spacing_m = 3.0;
  return sim::formation_slots(f, 7);
}

std::vector<Vector3d> transformed(const std::vector<Vector3d>& x, const Eigen::Matrix3d& r,
                                  double scale, const Vector3d& t) {
  std::vector<Vector3d> y;
  for (const auto& p : x) y.push_back(scale * (r * p) + t);
  return y;
}

TEST(PicoFormationSimilarity, ZeroForTheDesiredFormation) {
  const auto d = hexagon();
  EXPECT_NEAR(formation_similarity_cost(d, d), 0.0, 1e-15);
}

TEST(PicoFormationSimilarity, InvariantToTranslationRotationAndScale) {
  const auto d = hexagon();
  // A distorted formation, so invariance is checked at a nonzero value.
  auto a = d;
  a[1] += Vector3d(0.7, -0.4, 0.2);
  a[4] += Vector3d(-0.3, 0.5, -0.6);
  const double base = formation_similarity_cost(a, d);
  ASSERT_GT(base, 1e-3);
  const Eigen::Matrix3d rz = Eigen::AngleAxisd(0.83, Vector3d::UnitZ()).toRotationMatrix();
  const Eigen::Matrix3d r3 =
      Eigen::AngleAxisd(1.9, Vector3d(0.3, -0.8, 0.52).normalized()).toRotationMatrix();
  const Eigen::Matrix3d id = Eigen::Matrix3d::Identity();
  const Vector3d t(123.4, -56.7, 8.9);
  EXPECT_NEAR(formation_similarity_cost(transformed(a, id, 1.0, t), d), base, 1e-9);
  EXPECT_NEAR(formation_similarity_cost(transformed(a, rz, 1.0, Vector3d::Zero()), d), base, 1e-9);
  EXPECT_NEAR(formation_similarity_cost(transformed(a, r3, 1.0, Vector3d::Zero()), d), base, 1e-9);
  EXPECT_NEAR(formation_similarity_cost(transformed(a, id, 3.7, Vector3d::Zero()), d), base, 1e-9);
  EXPECT_NEAR(formation_similarity_cost(transformed(a, id, 0.05, Vector3d::Zero()), d), base, 1e-9);
  EXPECT_NEAR(formation_similarity_cost(transformed(a, r3, 2.5, t), d), base, 1e-9);
  // The desired formation itself, moved, turned and scaled, is still similar.
  EXPECT_NEAR(formation_similarity_cost(transformed(d, r3, 4.0, t), d), 0.0, 1e-12);
}

TEST(PicoFormationSimilarity, GrowsWithDistortion) {
  const auto d = hexagon();
  double prev = formation_similarity_cost(d, d);
  for (double stretch : {1.1, 1.3, 1.6, 2.2}) {
    auto a = d;
    for (auto& p : a) p.x() *= stretch;
    const double f = formation_similarity_cost(a, d);
    EXPECT_GT(f, prev + 1e-6) << "stretch " << stretch;
    prev = f;
  }
}

TEST(PicoFormationSimilarity, PositiveForPermutedSlots) {
  const auto d = hexagon();
  auto a = d;
  std::swap(a[0], a[1]);  // centre and an outer slot: distances change
  EXPECT_GT(formation_similarity_cost(a, d), 0.05);
  // A permutation that keeps every distance (a rotation of the ring by one
  // slot) is indistinguishable, as it should be for a distance-based measure.
  auto ring = d;
  std::rotate(ring.begin() + 1, ring.begin() + 2, ring.end());
  EXPECT_NEAR(formation_similarity_cost(ring, d), 0.0, 1e-12);
}

TEST(PicoFormationSimilarity, GradientMatchesFiniteDifferences) {
  const auto d = hexagon();
  auto a = d;
  a[2] += Vector3d(0.9, 0.3, -0.5);
  a[5] += Vector3d(-0.4, 0.8, 0.3);
  std::vector<Vector3d> g(a.size());
  const double sigma = 0.8;
  formation_similarity_cost(a, d, sigma, g);
  double gnorm = 0.0;
  for (size_t i = 0; i < a.size(); ++i) {
    for (int k = 0; k < 3; ++k) {
      auto ap = a, am = a;
      ap[i](k) += 1e-6;
      am[i](k) -= 1e-6;
      const double fd = (formation_similarity_cost(ap, d, sigma, {}) -
                         formation_similarity_cost(am, d, sigma, {})) /
                        2e-6;
      EXPECT_NEAR(g[i](k), fd, 1e-6) << "point " << i << " axis " << k;
      gnorm += fd * fd;
    }
  }
  EXPECT_GT(gnorm, 1e-4);
}

// ---- Parameters ------------------------------------------------------------

std::string write_temp(const std::string& name, const std::string& text) {
  const auto path = std::filesystem::temp_directory_path() / name;
  std::ofstream(path) << text;
  return path.string();
}

std::string error_of(const std::string& file) {
  try {
    make_pico(file);
  } catch (const UserError& e) {
    return e.what();
  }
  return "";
}

TEST(PicoParams, ErrorsNameKeyAndValue) {
  const std::vector<std::pair<std::string, std::string>> cases = {
      // file text, expected part of the message
      {"w_obstacle: -3\n", "'w_obstacle' = '-3': must be non-negative"},
      {"segments: 0\n", "'segments' = '0': must be in [1, 64]"},
      {"sigma: abc\n", "'sigma' = 'abc': expected a finite number"},
      {"algorithm: GN_DIRECT\n", "'algorithm' = 'GN_DIRECT': expected one of"},
      {"w_formaton: 1.0\n", "'w_formaton' = '1.0': unknown key"}};
  for (size_t i = 0; i < cases.size(); ++i) {
    const std::string file = write_temp("pico_test_" + std::to_string(i) + ".yaml", cases[i].first);
    const std::string msg = error_of(file);
    EXPECT_NE(msg.find(cases[i].second), std::string::npos) << "got: " << msg;
    EXPECT_NE(msg.find(file), std::string::npos) << "the message names the file: " << msg;
    std::filesystem::remove(file);
  }
}

// The shipped config lists every parameter at its default value.
TEST(PicoParams, ShippedConfigHoldsTheDefaults) {
  const std::string file = std::string(COADM_SOURCE_DIR) + "/configs/planners/pico.yaml";
  PicoParams p;
  p.segments = -1;  // every key must overwrite these sentinels
  p.horizon_range_frac = p.w_formation = p.w_obstacle = p.w_separation = p.w_smooth = p.w_threat =
      -1;
  p.w_progress = p.w_speed = p.sigma = p.safe_frac = p.separation_frac = p.cruise_frac = -1;
  p.min_altitude_m = p.yaw_gain = p.max_time_ms = p.xtol_rel = -1;
  p.replan_every = p.max_evals = p.seed_fan = -1;
  p.seed_fan_deg = p.seed_slow_frac = p.formation_fade = p.go_around_frac = p.velocity_tau_s = -1;
  p.algorithm = "";
  load_params(file, [&](YamlMap& m) { p.read(m); });
  const PicoParams d;
  EXPECT_EQ(p.segments, d.segments);
  EXPECT_EQ(p.horizon_range_frac, d.horizon_range_frac);
  EXPECT_EQ(p.replan_every, d.replan_every);
  EXPECT_EQ(p.w_formation, d.w_formation);
  EXPECT_EQ(p.w_obstacle, d.w_obstacle);
  EXPECT_EQ(p.w_separation, d.w_separation);
  EXPECT_EQ(p.w_threat, d.w_threat);
  EXPECT_EQ(p.w_smooth, d.w_smooth);
  EXPECT_EQ(p.w_progress, d.w_progress);
  EXPECT_EQ(p.w_speed, d.w_speed);
  EXPECT_EQ(p.sigma, d.sigma);
  EXPECT_EQ(p.safe_frac, d.safe_frac);
  EXPECT_EQ(p.separation_frac, d.separation_frac);
  EXPECT_EQ(p.cruise_frac, d.cruise_frac);
  EXPECT_EQ(p.min_altitude_m, d.min_altitude_m);
  EXPECT_EQ(p.yaw_gain, d.yaw_gain);
  EXPECT_EQ(p.algorithm, d.algorithm);
  EXPECT_EQ(p.max_evals, d.max_evals);
  EXPECT_EQ(p.max_time_ms, d.max_time_ms);
  EXPECT_EQ(p.xtol_rel, d.xtol_rel);
  EXPECT_EQ(p.seed_fan, d.seed_fan);
  EXPECT_EQ(p.seed_fan_deg, d.seed_fan_deg);
  EXPECT_EQ(p.seed_slow_frac, d.seed_slow_frac);
  EXPECT_EQ(p.formation_fade, d.formation_fade);
  EXPECT_EQ(p.go_around_frac, d.go_around_frac);
  EXPECT_EQ(p.velocity_tau_s, d.velocity_tau_s);
  EXPECT_EQ(make_pico(file)->name(), "pico");
}

}  // namespace
}  // namespace coadm::planners
