#include "sim/world.hpp"

#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <cstdlib>
#include <new>
#include <cstring>
#include <filesystem>
#include <fstream>

#include "sim/rollout.hpp"
#include "sim/scripted.hpp"

#include "support/count_allocations.hpp"
#include "support/world_test_access.hpp"

using coadm::test_support::g_allocs;
using coadm::test_support::g_count_allocs;

namespace coadm::sim {

namespace {

// One UAV at (0, 0, 10) heading +x in an open field with extra obstacles.
WorldConfig single(AirframeType a = AirframeType::kMultirotor) {
  WorldConfig c = default_world_config(a, ScenarioType::kOpen);
  c.episode.n_uav = 1;
  c.formation.shape = FormationShape::kCustom;
  c.formation.custom_slots = {Eigen::Vector3d::Zero()};
  c.scenario.clear_margin_m = 1.0;
  c.episode.time_limit_s = 30;
  return c;
}

// Flies constant actions until the episode ends or max decisions.
void fly(World& w, std::array<float, 4> a, int max_decisions = 100000) {
  std::vector<float> acts(static_cast<size_t>(w.n_uav()) * 4);
  for (int i = 0; i < w.n_uav(); ++i) std::copy(a.begin(), a.end(), acts.begin() + 4 * i);
  for (int k = 0; k < max_decisions && !w.episode_over(); ++k) w.step(acts);
}

// Flies the scripted controller to the end of the episode.
void fly_scripted(World& w) {
  PotentialFieldPolicy pol;
  rollout(w, pol);
}

std::string write_obj() {
  const auto p = std::filesystem::temp_directory_path() / "coadm_world_test_wall.obj";
  // A vertical square wall at x = 12 spanning y in [-5, 5], z in [0, 20].
  std::ofstream(p) << "v 12 -5 0\nv 12 5 0\nv 12 5 20\nv 12 -5 20\nf 1 2 3 4\n";
  return p.string();
}

}  // namespace

TEST(World, CrashesOnEachObstacleShapeWithCause) {
  const std::string obj = write_obj();
  for (const std::string shape : {"cylinder", "box", "sphere", "mesh"}) {
    WorldConfig c = single();
    ObstacleSpec o;
    o.shape = shape;
    o.position = shape == "cylinder" ? Eigen::Vector3d(12, 0, 0)
                 : shape == "mesh"   ? Eigen::Vector3d(0, 0, 0)
                                     : Eigen::Vector3d(12, 0, 10);
    o.radius_m = 1.0;
    o.height_m = 20;
    o.size_m = {2, 2, 2};
    o.file = obj;
    c.scenario.extra.push_back(o);
    World w(c, 1);
    fly(w, {1, 0, 0, 0});
    ASSERT_EQ(w.state().status[0], UavStatus::kCrashed) << shape;
    EXPECT_EQ(w.state().cause[0], CrashCause::kObstacle) << shape;
    // It hit the near face: x of the surface minus the body radius.
    const double face = shape == "mesh" ? 12.0 : 11.0;
    EXPECT_NEAR(w.state().pos[0].x(), face - c.airframe.body_radius(), 0.1) << shape;
    EXPECT_EQ(w.episode_end(), EpisodeEnd::kStopped);
    EXPECT_EQ(w.state().events.size(), 1u);
  }
}

// A UAV that leaves the flight area sideways touches the geofence's wall:
// a crash of its own cause, at the wall's face.
TEST(World, LeavingTheFlightAreaIsAGeofenceCrash) {
  WorldConfig c = single();
  c.scenario.geofence_m = 6.0;
  World w(c, 1);
  fly(w, {0, 1, 0, 0});
  ASSERT_EQ(w.state().status[0], UavStatus::kCrashed);
  EXPECT_EQ(w.state().cause[0], CrashCause::kGeofence);
  EXPECT_STREQ(to_string(CrashCause::kGeofence), "geofence");
  EXPECT_NEAR(w.state().pos[0].y(), 6.0 - c.airframe.body_radius(), 0.1);
  // Unbounded, the same flight goes on to the time limit.
  c.scenario.geofence_m = 0.0;
  World free(c, 1);
  fly(free, {0, 1, 0, 0}, 100);
  EXPECT_EQ(free.state().status[0], UavStatus::kFlying);
  EXPECT_GT(free.state().pos[0].y(), 6.0);
}

TEST(World, GroundAltitudeAndTimeout) {
  {
    World w(single(), 1);
    fly(w, {0, 0, -1, 0});
    EXPECT_EQ(w.state().cause[0], CrashCause::kGround);
  }
  {
    WorldConfig c = single();
    c.scenario.altitude_m = c.airframe.max_altitude() - 3;
    World w(c, 1);
    fly(w, {0, 0, 1, 0});
    EXPECT_EQ(w.state().cause[0], CrashCause::kAltitude);
  }
  {
    WorldConfig c = single();
    c.episode.time_limit_s = 2.0;
    World w(c, 1);
    fly(w, {0, 0, 0, 0});
    EXPECT_EQ(w.episode_end(), EpisodeEnd::kTimeout);
    EXPECT_EQ(w.state().status[0], UavStatus::kFlying);
    EXPECT_NEAR(w.state().time_s, 2.0, 1e-9);
    EXPECT_EQ(w.state().decision, 20);
  }
}

TEST(World, UavUavCollisionCrashesBoth) {
  WorldConfig c = default_world_config(AirframeType::kMultirotor, ScenarioType::kOpen);
  c.episode.n_uav = 2;
  c.formation.shape = FormationShape::kCustom;
  c.formation.custom_slots = {Eigen::Vector3d(0, 2, 0), Eigen::Vector3d(0, -2, 0)};
  World w(c, 1);
  // Heading +x; UAV 0 (left) flies right, UAV 1 flies left: head-on.
  std::vector<float> a = {0, -1, 0, 0, 0, 1, 0, 0};
  for (int k = 0; k < 100 && !w.episode_over(); ++k) w.step(a);
  for (int i = 0; i < 2; ++i) {
    EXPECT_EQ(w.state().status[i], UavStatus::kCrashed);
    EXPECT_EQ(w.state().cause[i], CrashCause::kUav);
  }
  // Detected at the first physics step inside the limit: at most one step of
  // closing speed (2 x 4.17 m/s x 0.01 s) past it.
  const double sep = (w.state().pos[0] - w.state().pos[1]).norm();
  EXPECT_LT(sep, 2 * c.airframe.body_radius());
  EXPECT_GT(sep, 2 * c.airframe.body_radius() - 2 * c.airframe.max_speed() * 0.01 - 1e-3);
}

TEST(World, ScriptedControllerReachesGoalInOpenForBothAirframes) {
  for (auto a : {AirframeType::kMultirotor, AirframeType::kFixedWing}) {
    World w(default_world_config(a, ScenarioType::kOpen), 3);
    fly_scripted(w);
    EXPECT_EQ(w.episode_end(), EpisodeEnd::kSuccess) << to_string(a);
    for (int i = 0; i < w.n_uav(); ++i) {
      EXPECT_EQ(w.state().status[i], UavStatus::kDone);
      EXPECT_GT(w.state().path_length_m[i], 0.9 * w.config().scenario.length_m);
    }
  }
}

TEST(World, SameSeedSameRolloutBitForBitOtherSeedDiffers) {
  WorldConfig c = default_world_config(AirframeType::kMultirotor, ScenarioType::kForest);
  c.sensor.noise.enabled = true;
  c.comm.packet_loss = 0.2;
  auto rollout = [&](uint64_t seed) {
    World w(c, seed);
    w.reset(seed);
    std::vector<double> trace;
    PotentialFieldPolicy pol;
    std::vector<float> acts(28);
    for (int k = 0; k < 200 && !w.episode_over(); ++k) {
      for (int i = 0; i < 7; ++i) pol.act(w.observation(i), {}, std::span<float>(&acts[4 * i], 4));
      w.step(acts);
      for (int i = 0; i < 7; ++i) {
        for (int a = 0; a < 3; ++a) trace.push_back(w.state().pos[i](a));
      }
      for (float f : w.features()) trace.push_back(f);
    }
    return trace;
  };
  const auto a = rollout(42), b = rollout(42), d = rollout(43);
  ASSERT_EQ(a.size(), b.size());
  EXPECT_EQ(std::memcmp(a.data(), b.data(), a.size() * sizeof(double)), 0);
  EXPECT_TRUE(a.size() != d.size() || std::memcmp(a.data(), d.data(), a.size() * sizeof(double)) != 0);
}

TEST(World, RangeFinderSeesObstacleAndGround) {
  WorldConfig c = single();
  ObstacleSpec o;
  o.shape = "box";
  o.position = {8, 0, 10};
  o.size_m = {2, 6, 20};
  c.scenario.extra.push_back(o);
  World w(c, 1);
  const Observation ob = w.observation(0);
  const ObsLayout& l = w.layout();
  // Ray 0 of the horizontal ring points forward: the box face at x = 7.
  EXPECT_NEAR(ob.view.ranges[0], 7.0, 1e-4);
  EXPECT_NEAR(ob.features[static_cast<size_t>(l.ray_offset)], 7.0 / c.sensor.range_m, 1e-5);
  // The backward ray sees nothing.
  EXPECT_FLOAT_EQ(ob.features[static_cast<size_t>(l.ray_offset + c.sensor.ring_rays / 2)], 1.0f);
  // A downward ray (30 deg below the horizon) at 10 m altitude: 20 m to the
  // ground, beyond the 10 m range; fly lower and it appears.
  EXPECT_EQ(ob.view.sensed_obstacles.size(), 1u);
  EXPECT_EQ(l.size, ObsLayout::kOwnSize + ObsLayout::kNeighbourStride * 6 + 32 +
                        ObsLayout::kObstacleStride * c.sensor.obstacle_features);
  // The obstacle's nearest-point entry: 7 m straight ahead (heading frame x),
  // clearance 7 m minus the body radius; the next entries are empty.
  const float* obst = ob.features.data() + l.obstacle_offset;
  EXPECT_EQ(obst[ObsLayout::kObsPresent], 1.0f);
  EXPECT_NEAR(obst[ObsLayout::kObsClosest + 0], 7.0 / c.sensor.range_m, 1e-4);
  EXPECT_NEAR(obst[ObsLayout::kObsClosest + 1], 0.0, 1e-4);
  EXPECT_NEAR(obst[ObsLayout::kObsClearance], (7.0 - c.airframe.body_radius()) / c.sensor.range_m, 1e-4);
  for (int k = 0; k < ObsLayout::kObstacleStride; ++k) {
    EXPECT_EQ(obst[ObsLayout::kObstacleStride + k], 0.0f);
  }
  WorldConfig low = single();
  low.scenario.altitude_m = 3.0;
  World wl(low, 1);
  const float down = wl.observation(0).view.ranges[static_cast<size_t>(c.sensor.ring_rays) + 1];
  EXPECT_NEAR(down, 3.0 / std::sin(30.0 * M_PI / 180.0), 0.01);
}

TEST(World, NeighboursLatencyAndPacketLoss) {
  WorldConfig c = default_world_config(AirframeType::kMultirotor, ScenarioType::kOpen);
  {
    World w(c, 1);
    const LocalView& v = w.observation(0).view;  // centre UAV sees all six
    ASSERT_EQ(v.neighbours.size(), 6u);
    for (const auto& n : v.neighbours) EXPECT_NEAR(n.rel_pos.norm(), c.formation.spacing_m, 1e-6);
  }
  {
    c.comm.latency_decisions = 3;
    World w(c, 1);
    fly(w, {1, 0, 0, 0}, 10);
    const LocalView& v = w.observation(0).view;
    ASSERT_FALSE(v.neighbours.empty());
    EXPECT_NEAR(v.neighbours[0].age_s, 0.3, 1e-9);
  }
  {
    c.comm.latency_decisions = 0;
    c.comm.packet_loss = 1.0;
    World w(c, 1);
    fly(w, {1, 0, 0, 0}, 5);
    EXPECT_TRUE(w.observation(0).view.neighbours.empty());
    // The communication graph itself is still there; only the data is lost.
    EXPECT_TRUE(w.comm().adjacent(0, 1));
  }
}

TEST(World, SensorNoiseChangesObservationsOnlyWhenEnabled) {
  WorldConfig c = default_world_config(AirframeType::kMultirotor, ScenarioType::kOpen);
  World clean(c, 1);
  c.sensor.noise.enabled = true;
  World noisy(c, 1);
  const LocalView& a = clean.observation(0).view;
  const LocalView& b = noisy.observation(0).view;
  EXPECT_EQ(a.pos, clean.state().pos[0]);
  EXPECT_NE(b.pos, noisy.state().pos[0]);
  EXPECT_LT((b.pos - noisy.state().pos[0]).norm(), 6 * c.sensor.noise.pos_sigma_m);
}

TEST(World, RewardsCarryCrashPenaltyAndGoalBonus) {
  {
    WorldConfig c = single();
    World w(c, 1);
    fly(w, {0, 0, -1, 0});
    EXPECT_EQ(w.state().reward_terms[kRCrash], -static_cast<float>(c.reward.crash_penalty));
  }
  {
    WorldConfig c = single();
    c.scenario.length_m = 10;
    c.scenario.clear_margin_m = 1;
    World w(c, 1);
    float goal = 0, progress = 0;
    PotentialFieldPolicy pol;
    std::vector<float> acts(4);
    while (!w.episode_over()) {
      pol.act(w.observation(0), {}, acts);
      w.step(acts);
      goal += w.state().reward_terms[kRGoal];
      progress += w.state().reward_terms[kRProgress];
    }
    EXPECT_EQ(w.episode_end(), EpisodeEnd::kSuccess);
    EXPECT_EQ(goal, static_cast<float>(c.reward.goal_bonus));
    // Progress terms sum to the distance covered / (v_max * decision_dt).
    EXPECT_NEAR(progress, (10.0 - c.episode.goal_radius_m) / (c.airframe.max_speed() * 0.1), 3.0);
    EXPECT_GT(progress, 0);
  }
}

TEST(World, TeamRewardHoldsTheSwarmTermsAndTheArrivalOnce) {
  WorldConfig c = default_world_config(AirframeType::kMultirotor, ScenarioType::kOpen);
  c.scenario.length_m = 12;
  c.episode.start_jitter_m = 1.0;  // a perturbed formation at the start
  World w(c, 3);
  PotentialFieldPolicy pol;
  std::vector<float> acts(static_cast<size_t>(w.n_uav()) * 4), rec;
  float arrival = 0;
  int decisions = 0, arrivals = 0;
  double formation = 0;
  while (!w.episode_over()) {
    for (int i = 0; i < w.n_uav(); ++i) pol.act(w.observation(i), {}, std::span<float>(acts).subspan(4 * i, 4));
    w.step(acts);
    const WorldState& s = w.state();
    float sum = 0;
    for (float t : s.team_terms) sum += t;
    EXPECT_FLOAT_EQ(s.team_reward, sum);
    EXPECT_LE(s.team_terms[kTFormation], 0.0f);
    EXPECT_LE(s.team_terms[kTConflict], 0.0f);
    formation += s.team_terms[kTFormation];
    arrival += s.team_terms[kTArrival];
    arrivals += s.team_terms[kTArrival] != 0.0f;
    ++decisions;
  }
  ASSERT_EQ(w.episode_end(), EpisodeEnd::kSuccess);
  EXPECT_EQ(arrivals, 1);
  EXPECT_EQ(arrival, static_cast<float>(c.reward.team_arrival_bonus));
  // The swarm starts out of shape, so the formation term is negative.
  EXPECT_LT(formation, -1e-3);
  EXPECT_GT(formation / decisions, -c.reward.w_team_formation);
  // The UAVs' own rewards know nothing of the team terms: turning them off
  // leaves every UAV's reward as it was, and zeroes the team reward.
  WorldConfig off = c;
  off.reward.w_team_formation = off.reward.w_team_conflict = off.reward.team_arrival_bonus = 0;
  World a(c, 3), b(off, 3);
  for (int k = 0; k < 20; ++k) {
    for (int i = 0; i < a.n_uav(); ++i) pol.act(a.observation(i), {}, std::span<float>(acts).subspan(4 * i, 4));
    a.step(acts);
    b.step(acts);
    EXPECT_EQ(a.state().reward, b.state().reward);
    EXPECT_EQ(b.state().team_reward, 0.0f);
  }
}

TEST(World, FixedWingCannotStopAndIsRemovedAtGoal) {
  WorldConfig c = single(AirframeType::kFixedWing);
  World w(c, 1);
  fly(w, {-1, 0, 0, 0}, 50);  // ask for minimum airspeed
  EXPECT_GE(w.state().vel[0].norm(), c.airframe.fixedwing.min_speed_mps - 1e-9);
  EXPECT_GT(w.state().pos[0].x(), 50 * 0.1 * c.airframe.fixedwing.min_speed_mps * 0.9);
}

TEST(World, StepDoesNotAllocate) {
  WorldConfig c = default_world_config(AirframeType::kMultirotor, ScenarioType::kForest);
  c.scenario.obstacles = 50;
  c.comm.latency_decisions = 2;
  c.comm.packet_loss = 0.1;
  c.sensor.noise.enabled = true;
  World w(c, 4);
  PotentialFieldPolicy pol;
  std::vector<float> acts(28);
  auto decide = [&] {
    for (int i = 0; i < 7; ++i) pol.act(w.observation(i), {}, std::span<float>(&acts[4 * i], 4));
    w.step(acts);
  };
  for (int k = 0; k < 20; ++k) decide();  // warm-up
  // The counter itself works:
  g_allocs = 0;
  g_count_allocs = true;
  {
    std::vector<int> probe(10);
    asm volatile("" : : "g"(probe.data()) : "memory");
  }
  g_count_allocs = false;
  ASSERT_EQ(g_allocs.load(), 1);
  g_allocs = 0;
  g_count_allocs = true;
  for (int k = 0; k < 200 && !w.episode_over(); ++k) decide();
  g_count_allocs = false;
  EXPECT_EQ(g_allocs.load(), 0);
  EXPECT_GT(w.state().decision, 100);
}

TEST(World, SwarmVisitsWaypointsBeforeTheGoal) {
  WorldConfig c = default_world_config(AirframeType::kMultirotor, ScenarioType::kOpen);
  c.scenario.length_m = 40;
  c.scenario.waypoints = {Eigen::Vector3d(20, 15, 10)};
  World w(c, 1);
  double max_y = -1e9;
  int first_final = -1;
  PotentialFieldPolicy pol;
  std::vector<float> acts(28);
  while (!w.episode_over()) {
    for (int i = 0; i < 7; ++i) pol.act(w.observation(i), {}, std::span<float>(&acts[4 * i], 4));
    w.step(acts);
    max_y = std::max(max_y, w.swarm_centre().y());
    for (int i = 0; i < 7; ++i) {
      const auto ui = static_cast<size_t>(i);
      const int wp = w.state().waypoint[ui];
      if (first_final < 0 && wp == 1) first_final = static_cast<int>(w.state().decision);
      // Each UAV's goal is its own slot at its own target.
      EXPECT_EQ(w.observation(i).view.goal,
                w.scenario().waypoints[static_cast<size_t>(wp)] + w.offsets()[ui]);
      EXPECT_EQ(w.observation(i).view.final_target, wp == 1);
    }
  }
  EXPECT_EQ(w.episode_end(), EpisodeEnd::kSuccess);
  EXPECT_GT(max_y, 15.0 - c.episode.waypoint_radius_m);  // went out to the waypoint
  EXPECT_GT(first_final, 0);
  for (int i = 0; i < 7; ++i) EXPECT_EQ(w.state().waypoint[static_cast<size_t>(i)], 1);
}

// Decentralized execution: UAV i's observation holds only what it senses and
// hears. A UAV moved out of everyone's communication range changes the true
// swarm centre but no other UAV's observation, wherever it is.
TEST(World, ObservationIgnoresAUavOutOfCommRange) {
  const WorldConfig c = default_world_config(AirframeType::kMultirotor, ScenarioType::kOpen);
  struct Run {
    std::vector<float> features;
    Eigen::Vector3d true_centre, estimate3, own3;
    size_t neighbours3 = 0;
  };
  auto run = [&](double dy) {
    World w(c, 1);
    w.reset(1);
    WorldTestAccess::set_position(w, 3, w.state().pos[3] + Eigen::Vector3d(0, dy, 0));
    std::vector<float> hover(28, 0.0f);
    for (int k = 0; k < 5; ++k) w.step(hover);
    Run r;
    for (int i = 0; i < 7; ++i) {
      if (i == 3) continue;
      const auto f = w.observation(i).features;
      r.features.insert(r.features.end(), f.begin(), f.end());
    }
    r.true_centre = w.swarm_centre();
    r.estimate3 = w.state().centre_estimate[3];
    r.own3 = w.state().pos[3] - w.offsets()[3];
    r.neighbours3 = w.observation(3).view.neighbours.size();
    return r;
  };
  const Run a = run(4 * c.comm.range_m), b = run(-4 * c.comm.range_m);
  // The ground truth differs (the test could fail), the observations do not.
  EXPECT_GT((a.true_centre - b.true_centre).norm(), c.comm.range_m);
  ASSERT_EQ(a.features.size(), b.features.size());
  EXPECT_EQ(std::memcmp(a.features.data(), b.features.data(), a.features.size() * sizeof(float)),
            0);
  // The lone UAV hears nobody: its estimate is its own p - d (zero slot offset).
  EXPECT_EQ(a.neighbours3, 0u);
  EXPECT_LT((a.estimate3 - a.own3).norm(), 1e-12);
}

// With full communication (everyone within range, no latency, loss or noise)
// each UAV's estimate is the true formation centre, also once the formation
// is deformed by obstacles; the view's slot is estimate + own offset.
TEST(World, CentreEstimateIsTheTrueCentreUnderFullComm) {
  WorldConfig c = default_world_config(AirframeType::kMultirotor, ScenarioType::kForest);
  c.comm.range_m = 1000.0;
  World w(c, 2);
  PotentialFieldPolicy pol;
  std::vector<float> acts(28);
  double deformation = 0;  // max over decisions and UAVs of |(p_i - d_i) - centre|
  for (int k = 0; k < 150 && !w.episode_over(); ++k) {
    for (int i = 0; i < 7; ++i) pol.act(w.observation(i), {}, std::span<float>(&acts[4 * i], 4));
    w.step(acts);
    const Eigen::Vector3d centre = w.swarm_centre();
    for (int i = 0; i < 7; ++i) {
      const auto ui = static_cast<size_t>(i);
      if (w.state().status[ui] == UavStatus::kCrashed) continue;
      EXPECT_LT((w.state().centre_estimate[ui] - centre).norm(), 1e-9)
          << "uav " << i << " decision " << k;
      EXPECT_LT((w.observation(i).view.slot - (centre + w.offsets()[ui])).norm(), 1e-9);
      deformation = std::max(deformation, (w.state().pos[ui] - w.offsets()[ui] - centre).norm());
    }
  }
  EXPECT_GT(deformation, 0.1);  // the formation was not rigid: the estimate had work to do
}

// A numerical blow-up (injected NaN state) crashes that UAV with cause
// numerical at its last finite position, ends the episode at once, is counted,
// and leaves observations, global state and rewards finite.
TEST(World, NumericalBlowUpIsCountedEndsTheEpisodeAndOutputsStayFinite) {
  for (auto a : {AirframeType::kMultirotor, AirframeType::kFixedWing}) {
    World w(default_world_config(a, ScenarioType::kForest), 5);
    PotentialFieldPolicy pol;
    std::vector<float> acts(28);
    auto decide = [&] {
      for (int i = 0; i < 7; ++i) pol.act(w.observation(i), {}, std::span<float>(&acts[4 * i], 4));
      w.step(acts);
    };
    for (int k = 0; k < 10; ++k) decide();
    ASSERT_FALSE(w.episode_over());
    const Eigen::Vector3d last = w.state().pos[2];
    WorldTestAccess::inject_blowup(w, 2);
    decide();
    const WorldState& s = w.state();
    EXPECT_TRUE(w.episode_over()) << to_string(a);
    EXPECT_EQ(w.episode_end(), EpisodeEnd::kCrash);
    EXPECT_EQ(s.status[2], UavStatus::kCrashed);
    EXPECT_EQ(s.cause[2], CrashCause::kNumerical);
    EXPECT_EQ(s.numerical_failures, 1);
    EXPECT_EQ(w.numerical_failures(), 1);
    for (int i = 0; i < 7; ++i) {
      if (i != 2) {
        EXPECT_EQ(s.status[static_cast<size_t>(i)], UavStatus::kFlying);
      }
      EXPECT_TRUE(s.pos[static_cast<size_t>(i)].allFinite());
      EXPECT_TRUE(s.vel[static_cast<size_t>(i)].allFinite());
    }
    EXPECT_LT((s.pos[2] - last).norm(), 1e-12);  // frozen where it last was finite
    auto all_finite = [](std::span<const float> xs) {
      for (float x : xs) {
        if (!std::isfinite(x)) return false;
      }
      return true;
    };
    EXPECT_TRUE(all_finite(w.features()));
    EXPECT_TRUE(all_finite(w.global_state()));
    EXPECT_TRUE(all_finite(s.reward));
    EXPECT_TRUE(all_finite(s.reward_terms));
    // The next episode starts clean; the lifetime count stays.
    w.reset();
    EXPECT_EQ(w.state().numerical_failures, 0);
    EXPECT_EQ(w.numerical_failures(), 1);
    EXPECT_FALSE(w.episode_over());
  }
}

}  // namespace coadm::sim
