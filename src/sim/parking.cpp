#include "sim/parking.hpp"

#include <algorithm>

#include "core/error.hpp"
#include "sim/actions.hpp"

namespace coadm::sim {

using Eigen::Vector3d;

Vector3d parked_velocity(const AirframeParams& airframe, const Vector3d& pos, const Vector3d& goal_slot) {
  const Vector3d to_goal = goal_slot - pos;
  if (airframe.type == AirframeType::kMultirotor) return to_goal;
  const FixedWingParams& fw = airframe.fixedwing;
  const Vector3d radial(-to_goal.x(), -to_goal.y(), 0.0);
  const double r = std::max(radial.norm(), 1e-6);
  const double r_loiter = 1.5 * fw.max_speed_mps / fw.max_turn_rate_rps;
  const Vector3d tangent(-radial.y() / r, radial.x() / r, 0.0);
  Vector3d v = fw.min_speed_mps * tangent + 0.5 * (r_loiter - r) * radial / r;
  v.z() = 0.5 * to_goal.z();
  return v;
}

void parked_action(const LocalView& truth, const Vector3d& goal_slot, std::span<float> action) {
  COADM_CHECK(truth.airframe != nullptr, "parked_action: the view names no airframe");
  action_from_velocity(truth, parked_velocity(*truth.airframe, truth.pos, goal_slot), 0.0, action);
}

}  // namespace coadm::sim
