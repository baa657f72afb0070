// Shared scenes and checks for the planner tests.
#pragma once

#include <gtest/gtest.h>

#include "sim/rollout.hpp"
#include "sim/world.hpp"

namespace coadm::planners::testing {

inline sim::WorldConfig open_world(sim::AirframeType a) {
  sim::WorldConfig c = sim::default_world_config(a, sim::ScenarioType::kOpen);
  if (a == sim::AirframeType::kMultirotor) c.scenario.length_m = 50;
  return c;
}

// A single cylinder across the straight line from start to goal, half way:
// radius 1.5 m for the multi-rotor (3 m spacing), 4 m for the fixed-wing.
inline sim::WorldConfig single_obstacle_world(sim::AirframeType a) {
  sim::WorldConfig c = open_world(a);
  sim::ObstacleSpec o;
  o.shape = "cylinder";
  o.position = {0.5 * c.scenario.length_m, 0.0, 0.0};
  o.radius_m = a == sim::AirframeType::kMultirotor ? 1.5 : 4.0;
  o.height_m = 3.0 * c.scenario.altitude_m;
  c.scenario.extra.push_back(o);
  return c;
}

struct Outcome {
  sim::EpisodeEnd end;
  int done = 0, crashed = 0;
  double min_obstacle_clearance = 1e9;  // min over the flight of surface distance - body [m]
  sim::RolloutStats stats;
};

// Flies one episode (scenario seed 1) of policy in a world of config c.
inline Outcome fly(const sim::WorldConfig& c, sim::Policy& policy, uint64_t seed = 1) {
  sim::World w(c, seed);
  w.reset(seed);
  policy.configure(w.policy_spec());
  Outcome o;
  o.stats = sim::rollout(w, policy, INT64_MAX, [&](const sim::World& ww) {
    for (int i = 0; i < ww.n_uav(); ++i) {
      if (ww.state().status[static_cast<size_t>(i)] != sim::UavStatus::kFlying) continue;
      const auto n = ww.scenario().field.nearest(ww.state().pos[static_cast<size_t>(i)], 50.0);
      if (n.obstacle >= 0) {
        o.min_obstacle_clearance =
            std::min(o.min_obstacle_clearance, n.distance - c.airframe.body_radius());
      }
    }
  });
  o.end = w.episode_end();
  for (auto s : w.state().status) {
    o.done += s == sim::UavStatus::kDone;
    o.crashed += s == sim::UavStatus::kCrashed;
  }
  return o;
}

// The checks every planner must pass in a scene: all at goal, no crash.
inline void expect_all_reach_goal(const Outcome& o, const std::string& what) {
  EXPECT_EQ(o.end, sim::EpisodeEnd::kSuccess) << what;
  EXPECT_EQ(o.crashed, 0) << what;
  EXPECT_EQ(o.done, 7) << what;
}

}  // namespace coadm::planners::testing
