// Observation layouts, documented in this one place (and printed by
// `coadm describe-obs`).
//
// Local observation of UAV i (float32, what its policy sees): all vectors are
// in the UAV's heading frame H (x forward along its yaw, y left, z up) so the
// policy is invariant to the direction of flight.
//
//   offset size  field                       scale
//   0      3     goal direction (unit)       -
//   3      1     goal distance               / scenario length, clipped to 2
//   4      3     formation-slot offset       / formation spacing, clipped to +-5
//   7      3     velocity                    / max speed
//   10     1     roll                        rad
//   11     1     pitch                       rad
//   12     2     sin, cos of yaw - formation heading
//   14     3     body rates                  / max angular rate
//   17     1     altitude above goal         / scenario altitude, clipped to +-2
//   18     1     elapsed time                / time limit
//   19     7k    k nearest neighbours (within comm range), each:
//                 present (0/1), relative position / comm range (3),
//                 relative velocity / max speed (3); zeros when absent
//   19+7k  R     range finder: ring of `ring_rays` horizontal rays, then the
//                 tilted rings (down first, then up), each hit distance / range
//                 (1 = nothing within range; the ground is sensed too)
//
// Global state (float32, for centralized critics): per UAV, 21 values
//   goal-slot offset / length (3), formation error / spacing (3),
//   velocity / max speed (3), roll-pitch-yaw rad (3), body rates / max rate (3),
//   nearest obstacle point relative / sensing range (3; zeros if none sensed),
//   status one-hot: flying, done, crashed (3)
// then elapsed time / time limit (1). Size 21 n + 1 (148 for 7 UAVs).
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "sim/config.hpp"

namespace coadm::sim {

struct ObsLayout {
  static constexpr int kOwnSize = 19;
  static constexpr int kNeighbourStride = 7;
  static constexpr int kGlobalPerUav = 21;

  int neighbours = 0;     // k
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

}  // namespace coadm::sim
