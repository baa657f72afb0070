// Observation layouts, documented in this one place (and printed by
// `coadm describe-obs`), and their encoders: World senses (sim/world.cpp) and
// calls encode_local_observation / encode_global_state to write the floats.
//
// Local observation of UAV i (float32, what its policy sees): all vectors are
// in the UAV's heading frame H (x forward along its yaw, y left, z up) so the
// policy is invariant to the direction of flight. It holds only what UAV i
// senses (own state, with sensor noise) and hears over the communication
// graph (neighbour packets, with range, latency, loss and max age); the names
// in brackets are ObsLayout's offsets.
//
//   offset size  field                       scale
//   0      3     goal direction (unit)       -                      [kGoalDir]
//   3      1     goal distance               / scenario length, clipped to 2  [kGoalDist]
//   4      3     formation-slot offset       / formation spacing, clipped to +-5  [kSlotOffset]
//   7      3     velocity                    / max speed            [kVelocity]
//   10     1     roll                        rad                    [kRoll]
//   11     1     pitch                       rad                    [kPitch]
//   12     2     sin, cos of yaw - formation heading                [kYawSin, kYawCos]
//   14     3     body rates                  / max angular rate     [kBodyRates]
//   17     1     altitude above goal         / scenario altitude, clipped to +-2  [kAltitude]
//   18     1     elapsed time                / time limit           [kTime]
//   19     10k   k nearest neighbours (within comm range), each:   [neighbour_offset]
//                 present (0/1), relative position / comm range (3),
//                 relative velocity / max speed (3), formation error against
//                 it ((p_j - p_i) - (d_j - d_i)) / formation spacing, clipped
//                 to +-5 (3; the packet names its sender); zeros when absent
//                 [kNbrPresent, kNbrRelPos, kNbrRelVel, kNbrSlotError;
//                  stride kNeighbourStride]
//   19+10k R     range finder: ring of `ring_rays` horizontal rays, then the
//                 tilted rings (down first, then up), each hit distance / range
//                 (1 = nothing within range; the ground is sensed too)  [ray_offset]
//   19+10k+R 5m  the m nearest sensed obstacles (sensor.obstacle_features), each:
//                 present (0/1), closest surface point relative to the UAV
//                 / sensing range (3), clearance / sensing range (1); nearest
//                 first, zeros when absent  [obstacle_offset; kObsPresent,
//                 kObsClosest, kObsClearance; stride kObstacleStride]
//
// Goal and slot come from the UAV's own estimate of the formation centre, never
// from the true swarm centroid (decentralized execution, DESIGN.md section 1):
//
//   c_i = ( (p_i - d_i) + sum_{j in N_i} (p~_j - d_j) ) / (1 + |N_i|)
//
// with p_i its sensed position, d_j UAV j's formation offset (the mission's,
// known to all), N_i the fresh neighbours it holds data about (received within
// comm.max_age_s, received position within comm.range_m, j not crashed) and
// p~_j the position in j's last received packet (comm.latency_decisions old,
// subject to comm.packet_loss and sensor noise). A one-hop consensus: each
// heard UAV votes for the centre it implies; a UAV that hears nobody has
// c_i = p_i - d_i (slot offset zero); with full communication and no latency,
// loss or noise c_i is the true centroid of the UAVs not crashed. Removed
// (done, fixed-wing) UAVs are not heard. Its slot is c_i + d_i (the formation-
// slot offset and LocalView::slot); its target is its own waypoint index w_i,
// advanced at a decision when |c_i - waypoint[w_i]| < episode.waypoint_radius_m;
// its goal (goal direction, distance, altitude, LocalView::goal) is
// waypoint[w_i] + d_i. State: WorldState::centre_estimate, WorldState::waypoint.
//
// Global state (float32, for centralized critics; ground truth, including the
// true centroid): per UAV, 21 values
//   goal-slot offset / length (3) [kGGoalOffset], formation error to the true
//   slot / spacing (3) [kGFormationError], velocity / max speed (3) [kGVelocity],
//   roll-pitch-yaw rad (3) [kGAttitude], body rates / max rate (3) [kGBodyRates],
//   nearest obstacle point relative / sensing range (3; zeros if none sensed)
//   [kGObstacle], status one-hot: flying, done, crashed (3) [kGStatus]
// then elapsed time / time limit (1). Size 21 n + 1 (148 for 7 UAVs).
#pragma once

#include <Eigen/Core>
#include <cmath>
#include <span>
#include <string>
#include <vector>

#include "sim/config.hpp"
#include "sim/policy.hpp"

namespace coadm::sim {

struct ObsLayout {
  // Own state, at the start of the local observation.
  static constexpr int kGoalDir = 0;     // 3
  static constexpr int kGoalDist = 3;    // 1
  static constexpr int kSlotOffset = 4;  // 3
  static constexpr int kVelocity = 7;    // 3
  static constexpr int kRoll = 10;       // 1
  static constexpr int kPitch = 11;      // 1
  static constexpr int kYawSin = 12;     // 1
  static constexpr int kYawCos = 13;     // 1
  static constexpr int kBodyRates = 14;  // 3
  static constexpr int kAltitude = 17;   // 1
  static constexpr int kTime = 18;       // 1
  static constexpr int kOwnSize = 19;
  // One neighbour entry (neighbour_offset + q * kNeighbourStride).
  static constexpr int kNbrPresent = 0;  // 1
  static constexpr int kNbrRelPos = 1;   // 3
  static constexpr int kNbrRelVel = 4;   // 3
  static constexpr int kNbrSlotError = 7;  // 3
  static constexpr int kNeighbourStride = 10;
  // One obstacle entry (obstacle_offset + q * kObstacleStride).
  static constexpr int kObsPresent = 0;    // 1
  static constexpr int kObsClosest = 1;    // 3: closest point relative / sensing range
  static constexpr int kObsClearance = 4;  // 1: clearance / sensing range
  static constexpr int kObstacleStride = 5;
  // One UAV's block of the global state (i * kGlobalPerUav), then the time.
  static constexpr int kGGoalOffset = 0;      // 3
  static constexpr int kGFormationError = 3;  // 3
  static constexpr int kGVelocity = 6;        // 3
  static constexpr int kGAttitude = 9;        // 3
  static constexpr int kGBodyRates = 12;      // 3
  static constexpr int kGObstacle = 15;       // 3
  static constexpr int kGStatus = 18;         // 3: flying, done, crashed
  static constexpr int kGlobalPerUav = 21;

  int neighbours = 0;     // k
  int obstacles = 0;      // nearest sensed obstacles (sensor.obstacle_features)
  int obstacle_offset = 0;
  int rays = 0;           // R
  int neighbour_offset = kOwnSize;
  int ray_offset = 0;
  int size = 0;           // local observation length
  int global_size = 0;    // global state length
  // Ray directions in the heading frame (unit vectors), in layout order.
  std::vector<Eigen::Vector3d> ray_dirs;

  static ObsLayout make(const SensorConfig& s, int n_uav);
  // One name per local feature, e.g. "nbr2.rel_pos.y", "ray17".
  std::vector<std::string> feature_names() const;
  std::string describe() const;
};

// v rotated about +z by yaw [rad]: heading frame -> world with +yaw, world ->
// heading frame with -yaw.
inline Eigen::Vector3d rotate_yaw(const Eigen::Vector3d& v, double yaw) {
  const double c = std::cos(yaw), s = std::sin(yaw);
  return {c * v.x() - s * v.y(), s * v.x() + c * v.y(), v.z()};
}

// Writes UAV v.uav's local observation (layout above, layout.size floats) from
// its view: own sensed state, goal and slot, neighbours, ranges, v.time_s.
// Scales come from cfg (scenario length and altitude, formation spacing, max
// speed and angular rate, comm and sensing range, time limit).
void encode_local_observation(const LocalView& v, const WorldConfig& cfg, const ObsLayout& layout,
                              std::span<float> out);

// What the global state holds about one UAV: ground truth, world frame.
struct GlobalUavState {
  Eigen::Vector3d pos = Eigen::Vector3d::Zero();         // [m]
  Eigen::Vector3d vel = Eigen::Vector3d::Zero();         // [m/s]
  Eigen::Vector3d rpy = Eigen::Vector3d::Zero();         // [rad]
  Eigen::Vector3d omega = Eigen::Vector3d::Zero();       // [rad/s]
  Eigen::Vector3d final_goal = Eigen::Vector3d::Zero();  // goal slot at the final target [m]
  Eigen::Vector3d slot = Eigen::Vector3d::Zero();        // true slot: true centre + offset [m]
  bool obstacle_sensed = false;
  Eigen::Vector3d obstacle_point = Eigen::Vector3d::Zero();  // nearest sensed obstacle point [m]
  bool flying = false, done = false, crashed = false;
};

// Writes the global state (layout.global_size floats) from every UAV's ground
// truth (uavs.size() == n) and the elapsed time [s].
void encode_global_state(std::span<const GlobalUavState> uavs, double time_s,
                         const WorldConfig& cfg, const ObsLayout& layout, std::span<float> out);

}  // namespace coadm::sim
