// ORCA-3D: the shared scenes for both airframes, head-on and crossing
// encounters of two UAVs, the LP against its geometry (and a brute-force
// check), the ORCA half-space, and parameter-file errors.
#include "planners/orca.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <atomic>
#include <cstdlib>
#include <random>

#include "core/error.hpp"
#include "planner_test_util.hpp"

#include "support/count_allocations.hpp"

using coadm::test_support::g_allocs;
using coadm::test_support::g_count_allocs;

namespace coadm::planners {
namespace {

using sim::AirframeType;

std::string airframe_name(const ::testing::TestParamInfo<AirframeType>& info) {
  return info.param == AirframeType::kMultirotor ? "Multirotor" : "FixedWing";
}

// ---- Shared scenes ---------------------------------------------------------

class OrcaScenes : public ::testing::TestWithParam<AirframeType> {};

TEST_P(OrcaScenes, OpenWorldAllReachGoal) {
  OrcaPolicy policy;
  const auto o = testing::fly(testing::open_world(GetParam()), policy);
  testing::expect_all_reach_goal(o, "open world");
}

TEST_P(OrcaScenes, SingleObstacleAllReachGoal) {
  OrcaPolicy policy;
  const auto o = testing::fly(testing::single_obstacle_world(GetParam()), policy);
  testing::expect_all_reach_goal(o, "single obstacle");
  EXPECT_GT(o.min_obstacle_clearance, 0.0);
}

// Steady state: decisions in a forest allocate nothing (scratch is reused).
TEST_P(OrcaScenes, NoAllocationPerDecision) {
  sim::WorldConfig c = sim::default_world_config(GetParam(), sim::ScenarioType::kForest);
  sim::World w(c, 3);
  w.reset(3);
  OrcaPolicy policy;
  policy.configure(w.policy_spec());
  std::vector<float> acts(static_cast<size_t>(w.n_uav() * sim::kActionDim), 0.0f);
  long allocs = 0, decisions = 0;
  g_allocs = 0;
  for (int k = 0; k < 300 && !w.episode_over(); ++k) {
    if (k >= 20) g_count_allocs = true;  // after a warm-up
    for (int i = 0; i < w.n_uav(); ++i) {
      if (w.state().status[static_cast<size_t>(i)] != sim::UavStatus::kFlying) continue;
      policy.act(w.observation(i), {}, std::span<float>(&acts[static_cast<size_t>(4 * i)], 4));
      decisions += k >= 20;
    }
    g_count_allocs = false;
    allocs = g_allocs.load();
    w.step(acts);
  }
  EXPECT_EQ(allocs, 0);
  EXPECT_GT(decisions, 500);
  // The counter itself works.
  g_allocs = 0;
  g_count_allocs = true;
  {
    std::vector<int> probe(10);
    asm volatile("" : : "g"(probe.data()) : "memory");
  }
  g_count_allocs = false;
  EXPECT_EQ(g_allocs.load(), 1);
}

INSTANTIATE_TEST_SUITE_P(Airframes, OrcaScenes,
                         ::testing::Values(AirframeType::kMultirotor, AirframeType::kFixedWing),
                         airframe_name);

// ---- Two-UAV encounters ----------------------------------------------------

// Gives each UAV a goal of the test's choosing (and no formation pull) and
// otherwise hands the observation to the real ORCA policy unchanged.
class GoalOverride : public sim::Policy {
 public:
  GoalOverride(sim::Policy& inner, std::vector<Vector3d> goals) : inner_(inner), goals_(std::move(goals)) {}
  std::string name() const override { return "goal-override(" + inner_.name() + ")"; }
  void configure(const sim::PolicySpec& spec) override {
    Policy::configure(spec);
    inner_.configure(spec);
  }
  void act(const sim::Observation& obs, std::span<float> recurrent, std::span<float> action) override {
    sim::LocalView v = obs.view;
    v.goal = goals_[static_cast<size_t>(v.uav)];
    v.slot = v.pos;  // no formation term
    v.final_target = true;
    inner_.act(sim::Observation{obs.features, v}, recurrent, action);
  }

 private:
  sim::Policy& inner_;
  std::vector<Vector3d> goals_;
};

struct Encounter {
  int crashed = 0;
  double min_separation = 1e9;  // centre distance, sampled at decisions [m]
  double max_off_line = 0.0;    // largest distance of a UAV from its start-goal line [m]
  bool both_reached = false;    // each came within goal_radius of its own goal
};

// Two UAVs in a custom two-slot formation fly to the given goals.
Encounter fly_two(AirframeType a, const Vector3d& slot0, const Vector3d& slot1,
                  const std::vector<Vector3d>& goals_rel, double max_time_s) {
  sim::WorldConfig c = testing::open_world(a);
  c.episode.n_uav = 2;
  c.formation.shape = sim::FormationShape::kCustom;
  c.formation.custom_slots = {slot0, slot1};
  sim::World w(c, 1);
  w.reset(1);
  const Vector3d start_centre = w.scenario().start;
  std::vector<Vector3d> starts, goals;
  for (int i = 0; i < 2; ++i) {
    starts.push_back(w.state().pos[static_cast<size_t>(i)]);
    goals.push_back(start_centre + goals_rel[static_cast<size_t>(i)]);
  }
  OrcaPolicy orca;
  GoalOverride policy(orca, goals);
  policy.configure(w.policy_spec());
  std::vector<float> actions(2 * sim::kActionDim, 0.0f);
  std::array<bool, 2> reached{false, false};
  Encounter e;
  while (!w.episode_over() && w.state().time_s < max_time_s && !(reached[0] && reached[1])) {
    for (int i = 0; i < 2; ++i) {
      std::span<float> act(actions.data() + i * sim::kActionDim, sim::kActionDim);
      if (w.state().status[static_cast<size_t>(i)] != sim::UavStatus::kFlying) continue;
      policy.act(w.observation(i), {}, act);
    }
    w.step(actions);
    const auto& pos = w.state().pos;
    e.min_separation = std::min(e.min_separation, (pos[0] - pos[1]).norm());
    for (size_t i = 0; i < 2; ++i) {
      const Vector3d line = (goals[i] - starts[i]).normalized();
      const Vector3d d = pos[i] - starts[i];
      e.max_off_line = std::max(e.max_off_line, (d - d.dot(line) * line).norm());
      reached[i] = reached[i] || (pos[i] - goals[i]).norm() < c.episode.goal_radius_m;
    }
  }
  for (auto s : w.state().status) e.crashed += s == sim::UavStatus::kCrashed;
  e.both_reached = reached[0] && reached[1];
  return e;
}

// Multi-rotors 10 m apart on the x axis swap places: exactly head-on, the
// symmetric case a 3-D velocity obstacle has no preferred side for.
TEST(OrcaEncounter, MultirotorHeadOnSwapKeepsSeparation) {
  const double body = sim::multirotor_preset().body_radius();
  const Vector3d a(-5, 0, 0), b(5, 0, 0);
  const Encounter e = fly_two(AirframeType::kMultirotor, a, b, {b, a}, 40.0);
  EXPECT_EQ(e.crashed, 0);
  EXPECT_GE(e.min_separation, 2.0 * body);
  EXPECT_TRUE(e.both_reached) << "deadlock? min separation " << e.min_separation;
  EXPECT_GT(e.max_off_line, 0.2) << "no avoidance manoeuvre: they cannot have passed";
}

// Fixed-wings (which cannot stop or turn around on the spot) 80 m apart
// abreast fly to each other's side 200 m ahead: the tracks cross half way
// at the same time, a collision course by symmetry.
TEST(OrcaEncounter, FixedWingCrossingKeepsSeparation) {
  const double body = sim::fixedwing_preset().body_radius();
  const Encounter e =
      fly_two(AirframeType::kFixedWing, {0, 40, 0}, {0, -40, 0}, {{200, -40, 0}, {200, 40, 0}}, 60.0);
  EXPECT_EQ(e.crashed, 0);
  EXPECT_GE(e.min_separation, 2.0 * body);
  EXPECT_TRUE(e.both_reached) << "min separation " << e.min_separation;
  EXPECT_GT(e.max_off_line, 1.0) << "no avoidance manoeuvre";
}

// ---- The linear program ----------------------------------------------------

Plane plane(const Vector3d& point, const Vector3d& normal) { return Plane{point, normal.normalized()}; }

TEST(OrcaLp, UnconstrainedReturnsPreferredClippedToMaxSpeed) {
  EXPECT_TRUE(solve_orca_lp({}, 10.0, Vector3d(1, 2, 3)).isApprox(Vector3d(1, 2, 3)));
  EXPECT_TRUE(solve_orca_lp({}, 10.0, Vector3d(30, 0, 40)).isApprox(Vector3d(6, 0, 8)));
}

TEST(OrcaLp, OnePlaneProjects) {
  const std::vector<Plane> p{plane({2, 0, 0}, {1, 0, 0})};  // v.x >= 2
  EXPECT_TRUE(solve_orca_lp(p, 10.0, Vector3d(0, 1, -1)).isApprox(Vector3d(2, 1, -1)));
  // Inactive plane: preferred unchanged.
  EXPECT_TRUE(solve_orca_lp(p, 10.0, Vector3d(3, 1, 0)).isApprox(Vector3d(3, 1, 0)));
  // Oblique plane through the origin, normal (1,1,0)/sqrt 2: projection of (0,-2,0).
  const std::vector<Plane> q{plane({0, 0, 0}, {1, 1, 0})};
  EXPECT_TRUE(solve_orca_lp(q, 10.0, Vector3d(0, -2, 0)).isApprox(Vector3d(1, -1, 0)));
}

TEST(OrcaLp, PlaneAndSpeedBall) {
  // x >= 3 and |v| <= 5, preferred (0, 5, 0): the nearest point is on the
  // circle x = 3, |v| = 5 toward +y.
  const std::vector<Plane> p{plane({3, 0, 0}, {1, 0, 0})};
  EXPECT_TRUE(solve_orca_lp(p, 5.0, Vector3d(0, 5, 0)).isApprox(Vector3d(3, 4, 0), 1e-9));
}

TEST(OrcaLp, TwoAndThreePlanes) {
  const std::vector<Plane> p2{plane({1, 0, 0}, {1, 0, 0}), plane({0, 1, 0}, {0, 1, 0})};
  EXPECT_TRUE(solve_orca_lp(p2, 10.0, Vector3d::Zero()).isApprox(Vector3d(1, 1, 0), 1e-9));
  std::vector<Plane> p3 = p2;
  p3.push_back(plane({0, 0, 1}, {0, 0, 1}));
  EXPECT_TRUE(solve_orca_lp(p3, 10.0, Vector3d::Zero()).isApprox(Vector3d(1, 1, 1), 1e-9));
}

TEST(OrcaLp, InfeasibleReturnsLeastViolating) {
  // x >= 2 and x <= -2: the least largest violation is 2, at x = 0.
  const std::vector<Plane> p{plane({2, 0, 0}, {1, 0, 0}), plane({-2, 0, 0}, {-1, 0, 0})};
  std::vector<Plane> scratch;
  const OrcaLpResult r = solve_orca_lp(p, 10.0, Vector3d(5, 1, 0), 0, scratch);
  EXPECT_FALSE(r.feasible);
  EXPECT_NEAR(r.velocity.x(), 0.0, 1e-9);
  EXPECT_LE(r.velocity.norm(), 10.0 + 1e-9);
  // A plane beyond the speed ball: the ball point deepest toward it.
  const std::vector<Plane> far{plane({20, 0, 0}, {1, 0, 0})};
  EXPECT_TRUE(solve_orca_lp(far, 10.0, Vector3d(0, 3, 0)).isApprox(Vector3d(10, 0, 0), 1e-9));
  // Three mutually infeasible planes (x >= 1, y >= 1, x + y <= -1): at the
  // min-max point all three are violated by the same amount.
  const std::vector<Plane> tri{plane({1, 0, 0}, {1, 0, 0}), plane({0, 1, 0}, {0, 1, 0}),
                               plane({-0.5, -0.5, 0}, {-1, -1, 0})};
  const Vector3d v = solve_orca_lp(tri, 10.0, Vector3d::Zero());
  const double v0 = 1.0 - v.x(), v1 = 1.0 - v.y(), v2 = (v.x() + v.y() + 1.0) / std::sqrt(2.0);
  EXPECT_NEAR(v0, v1, 1e-9);
  EXPECT_NEAR(v0, v2, 1e-9);  // all three equal at the min-max point
  EXPECT_GT(v0, 0.0);
}

TEST(OrcaLp, HardPlanesAreKeptWhenInfeasible) {
  // Hard x <= 1, soft x >= 3: the soft one is violated, the hard one kept.
  const std::vector<Plane> p{plane({1, 0, 0}, {-1, 0, 0}), plane({3, 0, 0}, {1, 0, 0})};
  std::vector<Plane> scratch;
  const OrcaLpResult hard = solve_orca_lp(p, 10.0, Vector3d::Zero(), 1, scratch);
  EXPECT_FALSE(hard.feasible);
  EXPECT_NEAR(hard.velocity.x(), 1.0, 1e-9);
  const OrcaLpResult soft = solve_orca_lp(p, 10.0, Vector3d::Zero(), 0, scratch);
  EXPECT_NEAR(soft.velocity.x(), 2.0, 1e-9);
}

// Random feasible programs: the answer satisfies every plane and the ball,
// and no random feasible sample is closer to preferred.
TEST(OrcaLp, MatchesBruteForceOnRandomPrograms) {
  std::mt19937_64 gen(7);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  auto rand_vec = [&] { return Vector3d(u(gen), u(gen), u(gen)); };
  const double vmax = 3.0;
  int checked = 0;
  for (int trial = 0; trial < 200; ++trial) {
    // Planes that all keep a known point inside the ball feasible.
    const Vector3d inside = 0.5 * vmax * rand_vec() / std::sqrt(3.0);
    std::vector<Plane> planes;
    const int n = 1 + trial % 8;
    for (int k = 0; k < n; ++k) {
      Vector3d nrm = rand_vec();
      if (nrm.norm() < 1e-3) nrm = Vector3d::UnitX();
      nrm.normalize();
      planes.push_back(Plane{inside - 0.3 * std::abs(u(gen)) * nrm, nrm});
    }
    const Vector3d pref = 2.0 * vmax * rand_vec();
    std::vector<Plane> scratch;
    const OrcaLpResult r = solve_orca_lp(planes, vmax, pref, 0, scratch);
    ASSERT_TRUE(r.feasible) << "trial " << trial;
    ASSERT_LE(r.velocity.norm(), vmax + 1e-9);
    for (const Plane& p : planes) ASSERT_LE(p.normal.dot(p.point - r.velocity), 1e-9) << "trial " << trial;
    const double best = (r.velocity - pref).norm();
    for (int s = 0; s < 2000; ++s) {
      const Vector3d x = vmax * rand_vec();
      if (x.norm() > vmax) continue;
      bool ok = true;
      for (const Plane& p : planes) ok = ok && p.normal.dot(p.point - x) <= 0.0;
      if (!ok) continue;
      ASSERT_GE((x - pref).norm(), best - 1e-9) << "trial " << trial;
      ++checked;
    }
  }
  EXPECT_GT(checked, 10000);  // the brute force did sample feasible points
}

// ---- The ORCA half-space -----------------------------------------------------

TEST(OrcaPlane, HeadOnPassesOnTheRightForBoth) {
  // A at the origin moving +x at 2 m/s, B 10 m ahead moving -x: closing at
  // 4 m/s, on collision course within tau = 3 s.
  const Vector3d va(2, 0, 0), vb(-2, 0, 0), pb(6, 0, 0);
  const Plane pa = orca_plane(pb, va - vb, va, 1.0, 3.0, 0.5, 0.1, 0.05);
  const Plane pbp = orca_plane(-pb, vb - va, vb, 1.0, 3.0, 0.5, 0.1, 0.05);
  // The current velocities are excluded (on collision course)...
  EXPECT_GT(pa.normal.dot(pa.point - va), 0.0);
  EXPECT_GT(pbp.normal.dot(pbp.point - vb), 0.0);
  // ...and each is pushed to its own right: A (facing +x) to -y, B to +y.
  EXPECT_LT(pa.normal.y(), -0.1);
  EXPECT_GT(pbp.normal.y(), 0.1);
  // Reciprocity: the two half-spaces are mirror images.
  EXPECT_TRUE(pa.normal.isApprox(-pbp.normal, 1e-9));
}

TEST(OrcaPlane, NoConstraintWhenDiverging) {
  const Vector3d va(-1, 0, 0);
  const Plane p = orca_plane(Vector3d(5, 0, 0), va, va, 1.0, 3.0, 0.5, 0.1);
  EXPECT_LE(p.normal.dot(p.point - va), 0.0);  // the current velocity stays feasible
}

TEST(OrcaPlane, StaticCutOffEqualsClearanceHalfSpace) {
  // At rest 4 m from a sphere of radius 1 (clearance 3 m), tau 1.5 s: the
  // plane is v . n >= -3 / 1.5 with n pointing away from the sphere.
  const Plane p = orca_plane(Vector3d(4, 0, 0), Vector3d::Zero(), Vector3d::Zero(), 1.0, 1.5, 1.0, 1.5);
  EXPECT_TRUE(p.normal.isApprox(Vector3d(-1, 0, 0), 1e-12));
  EXPECT_NEAR(p.normal.dot(p.point), -2.0, 1e-12);
}

// ---- Parameters --------------------------------------------------------------

std::string write_temp(const std::string& name, const std::string& text) {
  const auto path = std::filesystem::temp_directory_path() / name;
  std::ofstream(path) << text;
  return path.string();
}

TEST(OrcaParams, BadValueNamesKeyAndValue) {
  const std::string f = write_temp("coadm_orca_bad.yaml", "multirotor:\n  time_horizon_s: -2.5\n");
  try {
    make_orca(f);
    FAIL() << "expected ConfigError";
  } catch (const ConfigError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("multirotor.time_horizon_s"), std::string::npos) << msg;
    EXPECT_NE(msg.find("-2.5"), std::string::npos) << msg;
    EXPECT_NE(msg.find(f), std::string::npos) << msg;
  }
  std::filesystem::remove(f);
}

TEST(OrcaParams, UnknownKeyAndRangeRejected) {
  const std::string f = write_temp("coadm_orca_unknown.yaml", "fixedwing:\n  time_horizn_s: 3\n");
  EXPECT_THROW(make_orca(f), ConfigError);
  const std::string g = write_temp("coadm_orca_range.yaml", "head_on_deg: 60\n");
  try {
    make_orca(g);
    FAIL() << "expected ConfigError";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("head_on_deg"), std::string::npos) << e.what();
  }
  std::filesystem::remove(f);
  std::filesystem::remove(g);
}

TEST(OrcaParams, ShippedFileHoldsTheDefaults) {
  // Start from sentinels so every key must be in the file.
  OrcaParams p;
  const OrcaAirframeParams sentinel{-1, -1, -1, -1, -1, -1, -1};
  p.multirotor = p.fixedwing = sentinel;
  p.yaw_gain = p.head_on_deg = p.ground_clearance_m = p.static_neighbour_frac = p.parked_radius_m = -1;
  p.detour = false;
  p.fixedwing_min_speed_repair = false;
  load_params(std::string(COADM_SOURCE_DIR) + "/configs/planners/orca.yaml",
              [&](YamlMap& m) { p.read(m); });
  const OrcaParams d;
  for (auto [got, want] : {std::pair{&p.multirotor, &d.multirotor}, std::pair{&p.fixedwing, &d.fixedwing}}) {
    EXPECT_EQ(got->time_horizon_s, want->time_horizon_s);
    EXPECT_EQ(got->obstacle_time_horizon_s, want->obstacle_time_horizon_s);
    EXPECT_EQ(got->neighbour_radius_m, want->neighbour_radius_m);
    EXPECT_EQ(got->cruise_speed_frac, want->cruise_speed_frac);
    EXPECT_EQ(got->formation_gain, want->formation_gain);
    EXPECT_EQ(got->detour_margin_m, want->detour_margin_m);
    EXPECT_EQ(got->goal_approach_s, want->goal_approach_s);
  }
  EXPECT_EQ(p.yaw_gain, d.yaw_gain);
  EXPECT_EQ(p.head_on_deg, d.head_on_deg);
  EXPECT_EQ(p.ground_clearance_m, d.ground_clearance_m);
  EXPECT_EQ(p.detour, d.detour);
  EXPECT_EQ(p.static_neighbour_frac, d.static_neighbour_frac);
  EXPECT_EQ(p.parked_radius_m, d.parked_radius_m);
  EXPECT_EQ(p.fixedwing_min_speed_repair, d.fixedwing_min_speed_repair);
  EXPECT_EQ(make_orca("")->name(), "orca");
}

}  // namespace
}  // namespace coadm::planners
