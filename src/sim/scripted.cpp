#include "sim/scripted.hpp"

#include <algorithm>
#include <cmath>

#include "sim/actions.hpp"

namespace coadm::sim {

using Eigen::Vector3d;

namespace {

// Fixed-wing steering: it cannot stop or sidestep, so instead of a force it
// picks, among 48 headings, the one that best combines closeness to the goal
// heading with free distance to the obstacles' inflated bounding circles
// (inflated by threat margin and body radius); it slows to minimum airspeed
// (tightest turns) when the chosen way is free for less than two turn radii.
Vector3d fixedwing_heading_choice(const LocalView& v, const Vector3d& goal_dir, double speed) {
  const FixedWingParams& p = v.airframe->fixedwing;
  const double turn_r = speed / p.max_turn_rate_rps;
  const double range = v.sensing_range;
  const double goal_heading = std::atan2(goal_dir.y(), goal_dir.x());
  double best = -1e9, best_h = goal_heading, best_free = range;
  for (int k = 0; k < 48; ++k) {
    const double h = goal_heading + 2.0 * M_PI * k / 48.0;
    const double c = std::cos(h), s = std::sin(h);
    double free = range;
    for (int id : v.sensed_obstacles) {
      const geom::Aabb& b = v.field->obstacle(id).bounds;
      if (b.hi.z() < v.pos.z() - v.airframe->body_radius()) continue;  // below: fly over
      const double cx = 0.5 * (b.lo.x() + b.hi.x()) - v.pos.x();
      const double cy = 0.5 * (b.lo.y() + b.hi.y()) - v.pos.y();
      const double r = 0.5 * (b.hi - b.lo).head<2>().norm() + v.field->obstacle(id).threat_margin +
                       v.airframe->body_radius();
      const double along = cx * c + cy * s;
      const double perp2 = cx * cx + cy * cy - along * along;
      if (perp2 > r * r) continue;
      const double t = along - std::sqrt(r * r - perp2);
      if (t + 2.0 * std::sqrt(r * r - perp2) < 0) continue;  // behind
      free = std::min(free, std::max(0.0, t));
    }
    const double turn = std::abs(std::remainder(h - v.rpy.z(), 2.0 * M_PI));
    const double score = std::cos(h - goal_heading) + free / range - 0.2 * turn / M_PI;
    if (score > best) {
      best = score;
      best_h = h;
      best_free = free;
    }
  }
  const double vz = std::clamp(goal_dir.z() * speed, -1.0, 1.0);
  const double sp = best_free < 2.0 * turn_r ? p.min_speed_mps : speed;
  return Vector3d(sp * std::cos(best_h), sp * std::sin(best_h), vz);
}

}  // namespace

void PotentialFieldPolicy::act(const Observation& obs, std::span<float>, std::span<float> action) {
  const LocalView& v = obs.view;
  const AirframeParams& af = *v.airframe;
  const bool fixedwing = af.type == AirframeType::kFixedWing;
  const double vmax = af.max_speed();
  const double body = af.body_radius();
  const double d0 = p_.influence_m > 0 ? p_.influence_m : 0.4 * v.sensing_range;

  // Attraction to the own goal slot.
  const Vector3d to_goal = v.goal - v.pos;
  const double gd = to_goal.norm();
  const Vector3d goal_dir = gd > 1e-9 ? Vector3d(to_goal / gd) : Vector3d::Zero();

  // Obstacles: radial repulsion plus a tangential push around the obstacle on
  // the side that leads toward the goal (breaks the head-on local minimum).
  Vector3d avoid = Vector3d::Zero();
  double closest = d0;
  for (int id : v.sensed_obstacles) {
    Vector3d pt;
    const double d = v.field->distance(id, v.pos, &pt) - body - v.field->obstacle(id).threat_margin;
    if (d >= d0) continue;
    Vector3d away = v.pos - pt;
    away.z() *= 0.2;  // prefer going around over going up or down
    if (away.norm() < 1e-9) continue;
    away.normalize();
    const double w = (1.0 / std::max(d, 0.05) - 1.0 / d0) * (fixedwing ? d0 : 1.0);
    Vector3d tangent(-away.y(), away.x(), 0.0);
    if (tangent.dot(goal_dir) < 0) tangent = -tangent;
    // Only obstacles ahead need a way around.
    const double ahead = std::max(0.0, -away.dot(goal_dir));
    avoid += p_.repulsion_gain * w * (away + 1.5 * ahead * tangent);
    closest = std::min(closest, d);
  }
  // Neighbours: repulsion from the predicted closest approach within 1 s,
  // inside 60% of the formation spacing.
  const double spacing = std::max(v.offset.norm(), 0.5 * d0);
  for (const NeighbourInfo& n : v.neighbours) {
    const double w2 = n.rel_vel.squaredNorm();
    const double tc = w2 > 1e-9 ? std::clamp(-n.rel_pos.dot(n.rel_vel) / w2, 0.0, 1.0) : 0.0;
    const Vector3d r = n.rel_pos + tc * n.rel_vel;
    const double dn = r.norm();
    const double d = dn - 2.0 * body;
    const double d0n = 0.6 * spacing;
    if (d >= d0n || dn < 1e-9) continue;
    avoid -= 2.0 * p_.repulsion_gain * (1.0 / std::max(d, 0.05) - 1.0 / d0n) * r / dn;
  }

  // Formation keeping fades out near obstacles so the formation may deform.
  const double clear = std::clamp(closest / d0, 0.0, 1.0);
  Vector3d dir = goal_dir + p_.formation_gain * clear * (v.slot - v.pos) / std::max(1.0, (v.slot - v.pos).norm());
  const double cruise = p_.speed_frac * vmax * (0.4 + 0.6 * clear);
  const double speed = std::min(cruise, 0.5 * gd + 0.2);  // slow down within ~2 s of the goal
  Vector3d vel = dir.norm() > 1e-9 ? Vector3d(dir.normalized() * speed) : Vector3d::Zero();
  if (fixedwing) {
    // Heading choice replaces the obstacle force; neighbours still repel.
    Vector3d nbr = Vector3d::Zero();
    for (const NeighbourInfo& n : v.neighbours) {
      const double dn = n.rel_pos.norm();
      if (dn < 0.6 * spacing && dn > 1e-9) nbr -= (0.6 * spacing - dn) / (0.6 * spacing) * n.rel_pos / dn;
    }
    vel = fixedwing_heading_choice(v, (dir + nbr).normalized(), p_.speed_frac * vmax);
  } else {
    vel += avoid;
  }
  // Ground keeping.
  if (v.pos.z() < 2.0 + body) vel.z() += 1.0;
  if (vel.norm() > vmax) vel *= vmax / vel.norm();

  double yaw_rate = 0.0;
  if (!fixedwing && vel.head<2>().norm() > 0.3) {
    const double err = std::remainder(std::atan2(vel.y(), vel.x()) - v.rpy.z(), 2 * M_PI);
    yaw_rate = p_.yaw_gain * err;
  }
  action_from_velocity(v, vel, yaw_rate, action);
}

}  // namespace coadm::sim
