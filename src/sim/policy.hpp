// The decentralized policy interface shared by classical planners and learned
// policies: one UAV's local observation plus its recurrent state in, its
// normalized action out. A policy never sees another UAV's observation or the
// global state.
//
// The observation comes in two forms built from the same sensing pass:
//  - features: the flat float vector of sim/observation.hpp (for networks);
//  - view: the same information in world-frame SI units, plus the ids of the
//    obstacles within sensing range and read access to their geometry (the
//    local map a classical planner builds from its range sensor).
//
// Actions are 4 floats in [-1, 1] (see sim/actions.hpp for the mapping):
//   multi-rotor: velocity forward, left, up in the heading frame, yaw rate;
//   fixed-wing: airspeed, bank, flight-path angle, (unused).
#pragma once

#include <Eigen/Core>
#include <span>
#include <string>
#include <vector>

#include "geometry/geometry.hpp"
#include "sim/airframe.hpp"

namespace coadm::sim {

inline constexpr int kActionDim = 4;

struct NeighbourInfo {
  int id = -1;
  Eigen::Vector3d rel_pos = Eigen::Vector3d::Zero();  // neighbour - self, world [m]
  Eigen::Vector3d rel_vel = Eigen::Vector3d::Zero();  // [m/s]
  double age_s = 0.0;                                 // how old the data is
};

struct LocalView {
  int uav = 0;
  double time_s = 0.0;
  const AirframeParams* airframe = nullptr;
  // Own state as sensed (with sensor noise when enabled), world frame.
  Eigen::Vector3d pos = Eigen::Vector3d::Zero();    // [m]
  Eigen::Vector3d vel = Eigen::Vector3d::Zero();    // [m/s]
  Eigen::Vector3d rpy = Eigen::Vector3d::Zero();    // roll, pitch, yaw [rad]
  Eigen::Vector3d omega = Eigen::Vector3d::Zero();  // body rates [rad/s]
  double airspeed = 0.0;                            // fixed-wing airspeed [m/s]
  // Mission geometry. c is the UAV's own estimate of the formation centre (a
  // consensus over what it hears, sim/observation.hpp), never the true centroid;
  // its target index advances when c reaches the current target.
  Eigen::Vector3d goal = Eigen::Vector3d::Zero();    // own slot at its own current target [m]
  Eigen::Vector3d slot = Eigen::Vector3d::Zero();    // own formation slot now: c + offset [m]
  Eigen::Vector3d offset = Eigen::Vector3d::Zero();  // own formation offset, world [m]
  // The mission's formation: every UAV's offset d_j, world frame (index = id).
  std::span<const Eigen::Vector3d> formation_offsets;
  double formation_heading = 0.0;                    // [rad]
  bool final_target = true;                          // its goal is the last target
  // Neighbours within communication range, nearest first.
  std::span<const NeighbourInfo> neighbours;
  // Range finder: distances [m] along ray_dirs (world frame unit vectors).
  std::span<const float> ranges;
  std::span<const Eigen::Vector3d> ray_dirs;
  double sensing_range = 0.0;
  // Obstacles within sensing range and the field they index into.
  std::span<const int> sensed_obstacles;
  // The nearest of them (at most sensor.obstacle_features, nearest first):
  // closest surface point (world frame, with range noise), clearance
  // (distance to the surface minus the body radius) [m] and the obstacle's
  // index in the field (what tracks an obstacle from one decision to the next).
  struct ObstaclePoint {
    Eigen::Vector3d closest = Eigen::Vector3d::Zero();
    double clearance = 0.0;
    int id = -1;
  };
  std::span<const ObstaclePoint> nearest_obstacles;
  const geom::ObstacleField* field = nullptr;
};

struct Observation {
  std::span<const float> features;
  const LocalView& view;
};

// What a policy is told once before use.
struct PolicySpec {
  int obs_dim = 0;
  int action_dim = kActionDim;
  int n_uav = 0;
  AirframeType airframe = AirframeType::kMultirotor;
  double decision_dt_s = 0.1;
};

// A Policy instance serves one swarm (one world). It may keep per-UAV memory
// internally, indexed by view.uav, but each act() may use only that UAV's
// observation: execution stays decentralized.
class Policy {
 public:
  virtual ~Policy() = default;
  virtual std::string name() const = 0;
  virtual void configure(const PolicySpec& spec) { spec_ = spec; }
  // Floats of recurrent state kept per UAV between decisions (0: stateless).
  virtual int recurrent_size() const { return 0; }
  // Start of an episode for one UAV: reset its recurrent state.
  virtual void reset(int /*uav*/, std::span<float> recurrent) {
    for (float& x : recurrent) x = 0.0f;
  }
  // One decision for one UAV. action has kActionDim entries in [-1, 1].
  virtual void act(const Observation& obs, std::span<float> recurrent,
                   std::span<float> action) = 0;

 protected:
  PolicySpec spec_;
};

}  // namespace coadm::sim
