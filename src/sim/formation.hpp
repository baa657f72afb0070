// Formation geometry: slot offsets d_i in the formation frame (x forward
// along the start->goal heading, y left, z up) and the desired relative
// positions d_ij = d_i - d_j of Eq. 1.
#pragma once

#include <Eigen/Core>
#include <span>
#include <string>
#include <vector>

namespace coadm::sim {

enum class FormationShape { kHexagon, kLine, kV, kGrid, kCustom };
const char* to_string(FormationShape s);

struct FormationConfig {
  FormationShape shape = FormationShape::kHexagon;
  double spacing_m = 3.0;  // d: hexagon radius / neighbour spacing [m]
  std::vector<Eigen::Vector3d> custom_slots;  // for kCustom, formation frame [m]
};

// Slot offsets for n UAVs in the formation frame, centred on their mean.
// Hexagon: slot 0 at the centre, slots 1..n-1 evenly on a circle of radius d
// (six at 60 deg for seven UAVs). Line: abreast along y. V: leader in front,
// then alternating left/right wings back at 45 deg. Grid: rows of ceil(sqrt n)
// along y, rows stepping back along -x.
std::vector<Eigen::Vector3d> formation_slots(const FormationConfig& f, int n_uav);

// Rotates formation-frame offsets by heading (about z) into the world frame.
std::vector<Eigen::Vector3d> rotate_slots(const std::vector<Eigen::Vector3d>& slots,
                                          double heading);

// Radius of the smallest circle about the centre holding all slots [m].
double formation_radius(const std::vector<Eigen::Vector3d>& slots);

// SSIM of two equal-length vectors (Eq. 18's similarity of the actual and the
// reference pairwise distances), with C1 = (0.01 L)^2, C2 = (0.03 L)^2 and L
// the range of y (the reference):
//   SSIM = (2 mx my + C1)(2 sxy + C2) / ((mx^2 + my^2 + C1)(sx + sy + C2))
// 1 for x = y; the one definition behind the VSSIM metric and the swarm's
// formation reward.
double distance_ssim(std::span<const double> x, std::span<const double> y);

}  // namespace coadm::sim
