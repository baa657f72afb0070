// Seeded scenario generators: forest, mine, ruins, open. A scenario is the
// obstacle field plus the formation centres of start, waypoints and goal.
// The swarm flies along +x from start (0, 0, h) to goal (L, 0, h); the start
// and goal areas (formation radius + clear margin) hold no obstacle.
#pragma once

#include <cstdint>
#include <vector>

#include "geometry/geometry.hpp"
#include "sim/config.hpp"

namespace coadm::sim {

using geom::Vec3;

struct Scenario {
  geom::ObstacleField field;
  Vec3 start = Vec3::Zero();      // formation centre at t = 0 [m]
  Vec3 goal = Vec3::Zero();       // final formation centre [m]
  std::vector<Vec3> waypoints;    // formation centres in order, ending with goal
  double heading = 0.0;           // formation heading, start -> goal [rad]
  double clear_radius = 0.0;      // start/goal clear radius [m]
  double geofence_m = 0.0;        // flight area |y| < this (0: unbounded) [m];
                                  // its two walls are the field's last obstacles
  uint64_t seed = 0;
};

// Builds the scenario of world config c for a seed: same seed, same scenario.
// Throws UserError when the requested obstacles cannot be placed (too many for
// the area and gap) or an explicit mesh overlaps the start or goal area.
Scenario generate_scenario(const WorldConfig& c, uint64_t seed);

}  // namespace coadm::sim
