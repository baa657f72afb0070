// Helpers shared by the classical planners: the local map built from a UAV's
// view (obstacles within sensing range with their clearance) and loading a
// planner's parameter file.
#pragma once

#include <Eigen/Core>
#include <functional>
#include <string>
#include <vector>

#include "core/yaml.hpp"
#include "sim/policy.hpp"

namespace coadm::planners {

using Eigen::Vector3d;

// One sensed obstacle as seen from the UAV.
struct ObstaclePoint {
  int id = -1;
  Vector3d closest = Vector3d::Zero();  // closest surface point [m]
  double clearance = 0.0;  // distance - body radius - threat margin [m] (< 0: inside threat zone)
  double margin = 0.0;     // the obstacle's threat margin [m]
};

// Fills out with every sensed obstacle of the view (out is cleared first).
void sensed_obstacle_points(const sim::LocalView& v, std::vector<ObstaclePoint>& out);

// Loads a planner's parameters: an empty path keeps the defaults; otherwise
// read(map) reads the keys and unknown keys are rejected (ConfigError naming
// file, key and value).
void load_params(const std::string& file, const std::function<void(YamlMap&)>& read);

// The airframe-appropriate speed scale: cruise speed as a fraction of max.
inline double cruise_speed(const sim::LocalView& v, double frac) {
  return frac * v.airframe->max_speed();
}

}  // namespace coadm::planners
