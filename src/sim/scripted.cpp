#include "sim/scripted.hpp"

#include <algorithm>
#include <cmath>

#include "sim/actions.hpp"

namespace coadm::sim {

using Eigen::Vector3d;

void PotentialFieldPolicy::act(const Observation& obs, std::span<float>, std::span<float> action) {
  const LocalView& v = obs.view;
  const AirframeParams& af = *v.airframe;
  const double vmax = af.max_speed();
  const double body = af.body_radius();
  const double d0 = p_.influence_m > 0 ? p_.influence_m : 0.4 * v.sensing_range;

  // Attraction to the own goal slot, plus formation keeping toward the slot.
  Vector3d to_goal = v.goal - v.pos;
  const double gd = to_goal.norm();
  Vector3d dir = gd > 1e-9 ? Vector3d(to_goal / gd) : Vector3d::Zero();
  dir += p_.formation_gain * (v.slot - v.pos) / std::max(1.0, (v.slot - v.pos).norm());
  const double cruise = p_.speed_frac * vmax;
  // Slow down within 2 s of the goal (multi-rotor can stop; fixed-wing cannot).
  const double speed = std::min(cruise, 0.5 * gd + 0.2);
  Vector3d vel = dir.norm() > 1e-9 ? Vector3d(dir.normalized() * speed) : Vector3d::Zero();

  // Repulsion from sensed obstacles (closest surface point) and neighbours.
  for (int id : v.sensed_obstacles) {
    Vector3d closest;
    const double d = v.field->distance(id, v.pos, &closest) - body;
    if (d >= d0) continue;
    Vector3d away = v.pos - closest;
    away.z() *= 0.2;  // prefer going around over going up or down
    if (away.norm() < 1e-9) continue;
    vel += p_.repulsion_gain * (1.0 / std::max(d, 0.05) - 1.0 / d0) * away.normalized();
  }
  for (const NeighbourInfo& n : v.neighbours) {
    const double d = n.rel_pos.norm() - 2.0 * body;
    const double d0n = std::min(d0, 0.8 * (v.offset.norm() > 0 ? v.offset.norm() : d0));
    if (d >= d0n || n.rel_pos.norm() < 1e-9) continue;
    vel -= 0.5 * p_.repulsion_gain * (1.0 / std::max(d, 0.05) - 1.0 / d0n) * n.rel_pos.normalized();
  }
  // Ground keeping.
  if (v.pos.z() < 2.0 + body) vel.z() += 1.0;
  if (vel.norm() > vmax) vel *= vmax / vel.norm();

  double yaw_rate = 0.0;
  if (af.type == AirframeType::kMultirotor && vel.head<2>().norm() > 0.3) {
    const double err = std::remainder(std::atan2(vel.y(), vel.x()) - v.rpy.z(), 2 * M_PI);
    yaw_rate = p_.yaw_gain * err;
  }
  action_from_velocity(v, vel, yaw_rate, action);
}

}  // namespace coadm::sim
