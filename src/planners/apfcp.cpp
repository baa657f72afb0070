#include "planners/apfcp.hpp"

#include <algorithm>
#include <cmath>

#include "sim/actions.hpp"

namespace coadm::planners {

void ApfcpParams::read(YamlMap& m) {
  m.get("cruise_speed_frac", cruise_speed_frac, Range{0.05, 1.0});
  m.get("saturation_m", saturation_m, Positive{});
  m.get("repulsion_gain", repulsion_gain, NonNegative{});
  m.get("influence_frac", influence_frac, Range{0.01, 1.0});
  m.get("sigma_frac", sigma_frac, Range{0.01, 10.0});
  m.get("tangent_gain", tangent_gain, NonNegative{});
  m.get("consensus_gain", consensus_gain, NonNegative{});
  m.get("horizon_s", horizon_s, Positive{});
  m.get("separation_frac", separation_frac, Range{0.0, 2.0});
  m.get("separation_gain", separation_gain, NonNegative{});
  m.get("yaw_gain", yaw_gain, NonNegative{});
  m.get("fixedwing_lookahead_s", fixedwing_lookahead_s, NonNegative{});
}

Vector3d ApfcpPolicy::acceleration(const sim::LocalView& v) {
  const double vmax = v.airframe->max_speed();
  const double cruise = p_.cruise_speed_frac * vmax;
  const bool fixedwing = v.airframe->type == sim::AirframeType::kFixedWing;

  // Bounded attraction toward the own goal slot; it is also v_ref.
  const Vector3d to_goal = v.goal - v.pos;
  const double rho_g = to_goal.norm();
  Vector3d f_att = cruise * to_goal / std::max(rho_g, p_.saturation_m);
  if (!fixedwing && v.final_target) f_att *= std::min(1.0, rho_g / (2.0 * cruise) + 0.1);  // arrive
  const Vector3d goal_dir = rho_g > 1e-9 ? Vector3d(to_goal / rho_g) : Vector3d::Zero();

  // Improved repulsion: exponential in the clearance, scaled by goal distance.
  const double rho0 = p_.influence_frac * v.sensing_range;
  const double sigma = p_.sigma_frac * rho0;
  const double goal_scale = std::min(1.0, rho_g / rho0);
  // The fixed-wing cannot brake: it sees obstacles from where it will be
  // after its look-ahead time (a predictive field), the multi-rotor from here.
  sensed_obstacle_points(v, obstacles_);
  const double lookahead = fixedwing ? p_.fixedwing_lookahead_s : 0.0;
  if (lookahead > 0) {
    const Vector3d ahead_pos = v.pos + lookahead * v.vel;
    for (ObstaclePoint& o : obstacles_) {
      Vector3d c;
      const double d = v.field->distance(o.id, ahead_pos, &c) - v.airframe->body_radius() - o.margin;
      if (d < o.clearance) {
        o.clearance = d;
        o.closest = c + (v.pos - ahead_pos);  // direction as seen from the predicted point
      }
    }
  }
  Vector3d f_rep = Vector3d::Zero();
  for (const ObstaclePoint& o : obstacles_) {
    if (o.clearance >= rho0) continue;
    Vector3d away = v.pos - o.closest;
    away.z() *= 0.2;  // around rather than over
    if (away.norm() < 1e-9) continue;
    away.normalize();
    const double floor_e = std::exp(-rho0 / sigma);
    const double mag = p_.repulsion_gain * cruise *
                       (std::exp(-std::max(o.clearance, 0.0) / sigma) - floor_e) / (1.0 - floor_e) *
                       goal_scale / p_.horizon_s;
    Vector3d tangent(-away.y(), away.x(), 0.0);
    if (tangent.dot(goal_dir) < 0) tangent = -tangent;
    const double ahead = std::max(0.0, -away.dot(goal_dir));
    f_rep += mag * (away + p_.tangent_gain * ahead * tangent);
  }

  // Consensus on formation offsets over the communication graph, plus
  // separation from neighbours that come too close.
  Vector3d consensus = Vector3d::Zero(), separation = Vector3d::Zero();
  const double body = v.airframe->body_radius();
  const double spacing = std::max(v.offset.norm(), 2.0 * body + 0.5);
  for (const sim::NeighbourInfo& n : v.neighbours) {
    if (n.id < 0 || static_cast<size_t>(n.id) >= v.formation_offsets.size()) continue;
    const Vector3d d_ij = v.offset - v.formation_offsets[static_cast<size_t>(n.id)];
    consensus -= p_.consensus_gain * ((-n.rel_pos) - d_ij);  // p_i - p_j = -rel_pos
    // Separation from the predicted closest approach within the horizon.
    const double w2 = n.rel_vel.squaredNorm();
    const double tc =
        w2 > 1e-9 ? std::clamp(-n.rel_pos.dot(n.rel_vel) / w2, 0.0, p_.horizon_s) : 0.0;
    const Vector3d r = n.rel_pos + tc * n.rel_vel;
    const double dist = r.norm();
    const double sep = p_.separation_frac * spacing;
    if (dist < sep && dist > 1e-9) {
      separation -= p_.separation_gain * (sep - dist) / std::max(dist - 2 * body, 0.05) * r / dist;
      // Vertical deconfliction by id order (lower id climbs): what an
      // airframe that cannot stop has left when paths cross.
      separation.z() += (v.uav < n.id ? 1.0 : -1.0) * p_.separation_gain * (sep - dist) / sep;
    }
  }
  // Formation keeping yields near obstacles so the swarm may deform.
  double closest = rho0;
  for (const ObstaclePoint& o : obstacles_) closest = std::min(closest, o.clearance);
  consensus *= std::clamp(closest / rho0, 0.0, 1.0);

  const Vector3d v_ref = f_att;
  // The attraction enters as the reference velocity v_ref.
  return f_rep + consensus + separation - (v.vel - v_ref) / p_.horizon_s;
}

void ApfcpPolicy::act(const sim::Observation& obs, std::span<float>, std::span<float> action) {
  const sim::LocalView& v = obs.view;
  Vector3d vel = v.vel + p_.horizon_s * acceleration(v);
  if (v.pos.z() < 2.0 + v.airframe->body_radius()) vel.z() = std::max(vel.z(), 0.5);  // ground
  const double vmax = v.airframe->max_speed();
  if (vel.norm() > vmax) vel *= vmax / vel.norm();
  double yaw_rate = 0.0;
  if (v.airframe->type == sim::AirframeType::kMultirotor && vel.head<2>().norm() > 0.3) {
    yaw_rate = p_.yaw_gain * std::remainder(std::atan2(vel.y(), vel.x()) - v.rpy.z(), 2 * M_PI);
  }
  sim::action_from_velocity(v, vel, yaw_rate, action);
}

std::unique_ptr<sim::Policy> make_apfcp(const std::string& params_file) {
  ApfcpParams p;
  load_params(params_file, [&](YamlMap& m) { p.read(m); });
  return std::make_unique<ApfcpPolicy>(p);
}

}  // namespace coadm::planners
