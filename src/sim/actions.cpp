#include "sim/actions.hpp"

#include <algorithm>
#include <cmath>

namespace coadm::sim {

namespace {
double clip1(float x) { return std::isfinite(x) ? std::clamp(static_cast<double>(x), -1.0, 1.0) : 0.0; }
}  // namespace

int sanitize_action(std::span<float> a) {
  int bad = 0;
  for (float& x : a) {
    if (!std::isfinite(x)) {
      x = 0.0f;
      ++bad;
    }
    x = std::clamp(x, -1.0f, 1.0f);
  }
  return bad;
}

MultirotorCommand multirotor_command(const MultirotorParams& p, double yaw,
                                     std::span<const float> a) {
  const double fwd = clip1(a[0]) * p.max_speed_mps, left = clip1(a[1]) * p.max_speed_mps;
  const double c = std::cos(yaw), s = std::sin(yaw);
  const Eigen::Vector3d v(c * fwd - s * left, s * fwd + c * left, clip1(a[2]) * p.max_climb_rate_mps);
  return clamp_command(p, v, clip1(a[3]) * p.max_yaw_rate_cmd_rps);
}

FixedWingCommand fixedwing_command(const FixedWingParams& p, const FixedWingState& s,
                                   std::span<const float> a) {
  FixedWingCommand raw;
  raw.airspeed = p.min_speed_mps + 0.5 * (clip1(a[0]) + 1.0) * (p.max_speed_mps - p.min_speed_mps);
  raw.bank = clip1(a[1]) * p.bank_limit(std::max(s.airspeed, p.min_speed_mps));
  const double g = clip1(a[2]);
  raw.gamma = g >= 0 ? g * p.max_climb_angle_rad : g * p.max_descent_angle_rad;
  return clamp_command(p, s, raw);
}

void action_from_velocity(const LocalView& v, const Eigen::Vector3d& vel, double yaw_rate,
                          std::span<float> action) {
  const AirframeParams& af = *v.airframe;
  if (af.type == AirframeType::kMultirotor) {
    const MultirotorParams& p = af.multirotor;
    const double yaw = v.rpy.z(), c = std::cos(yaw), s = std::sin(yaw);
    action[0] = static_cast<float>(std::clamp((c * vel.x() + s * vel.y()) / p.max_speed_mps, -1.0, 1.0));
    action[1] = static_cast<float>(std::clamp((-s * vel.x() + c * vel.y()) / p.max_speed_mps, -1.0, 1.0));
    action[2] = static_cast<float>(std::clamp(vel.z() / p.max_climb_rate_mps, -1.0, 1.0));
    action[3] = static_cast<float>(std::clamp(yaw_rate / p.max_yaw_rate_cmd_rps, -1.0, 1.0));
    return;
  }
  const FixedWingParams& p = af.fixedwing;
  const double speed = std::clamp(vel.norm(), p.min_speed_mps, p.max_speed_mps);
  action[0] = static_cast<float>(2.0 * (speed - p.min_speed_mps) / (p.max_speed_mps - p.min_speed_mps) - 1.0);
  // Heading error -> turn rate (first order, 1 s) -> coordinated bank.
  const double heading_des = vel.head<2>().norm() > 1e-6 ? std::atan2(vel.y(), vel.x()) : v.rpy.z();
  const double err = std::remainder(heading_des - v.rpy.z(), 2.0 * M_PI);
  const double rate = std::clamp(1.0 * err, -p.max_turn_rate_rps, p.max_turn_rate_rps);
  const double va = std::max(v.airspeed, p.min_speed_mps);
  const double bank = std::atan(rate * va / kGravity);
  action[1] = static_cast<float>(std::clamp(bank / p.bank_limit(va), -1.0, 1.0));
  const double gamma = std::atan2(vel.z(), std::max(vel.head<2>().norm(), 1e-6));
  action[2] = static_cast<float>(gamma >= 0 ? std::min(1.0, gamma / p.max_climb_angle_rad)
                                            : std::max(-1.0, gamma / p.max_descent_angle_rad));
  action[3] = 0.0f;
}

}  // namespace coadm::sim
