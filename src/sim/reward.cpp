#include "sim/reward.hpp"

#include <algorithm>
#include <cmath>

namespace coadm::sim {

double speed_reward(double speed, double desired_speed, double optimal_speed) {
  return std::exp(-std::abs(speed - desired_speed) / optimal_speed);
}

double angular_reward(double rate_dps, double desired_rate_dps) {
  return 1.0 - std::min(1.0, std::abs(rate_dps - desired_rate_dps) / 360.0);
}

Eigen::Vector3d attraction_force(const Eigen::Vector3d& pos, const Eigen::Vector3d& goal,
                                 double eta) {
  const Eigen::Vector3d d = goal - pos;
  return eta * d / std::max(1.0, d.norm());
}

Eigen::Vector3d repulsion_force(double clearance, const Eigen::Vector3d& away, double beta,
                                double d0, double goal_factor) {
  if (clearance >= d0) return Eigen::Vector3d::Zero();
  const double d = std::max(clearance, 0.05);
  return beta * (1.0 / d - 1.0 / d0) / (d * d) * goal_factor * away;
}

double obstacle_reward(const Eigen::Vector3d& vel, const Eigen::Vector3d& force, double clearance,
                       double safe_distance) {
  const double vn = vel.norm(), fn = force.norm();
  const double align = (vn > 1e-6 && fn > 1e-9) ? vel.dot(force) / (vn * fn) : 0.0;
  return align - std::max(0.0, (safe_distance - clearance) / safe_distance);
}

}  // namespace coadm::sim
