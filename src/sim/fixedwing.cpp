#include "sim/fixedwing.hpp"

#include <algorithm>
#include <cmath>

namespace coadm::sim {

namespace {

struct Deriv {
  Eigen::Vector3d dpos;
  double dv, dchi, dgamma, dphi;
};

double drag(const FixedWingParams& p, const PhysicsFlags& f, double v) {
  return f.drag ? 0.5 * kAirDensity * v * v * p.drag_coefficient * p.wing_area_m2 : 0.0;
}

double g_of(const PhysicsFlags& f) { return f.gravity ? kGravity : 0.0; }

Deriv deriv(const FixedWingParams& p, const PhysicsFlags& f, const FixedWingState& s,
            const FixedWingCommand& c) {
  Deriv d;
  const double cg = std::cos(s.gamma);
  d.dpos = s.airspeed * Eigen::Vector3d(cg * std::cos(s.heading), cg * std::sin(s.heading),
                                        std::sin(s.gamma));
  const double g = g_of(f);
  const double dr = drag(p, f, s.airspeed);
  // Airspeed loop: thrust that cancels drag and gravity plus a first-order
  // approach to the commanded airspeed, within the propulsion limits.
  const double t_req = dr + p.mass_kg * g * std::sin(s.gamma) +
                       p.mass_kg * (c.airspeed - s.airspeed) / p.airspeed_time_constant_s;
  const double thrust = std::clamp(t_req, -p.max_brake_n, p.max_thrust_n);
  d.dv = (thrust - dr) / p.mass_kg - g * std::sin(s.gamma);
  d.dchi = fixedwing_turn_rate(p, s);
  d.dphi = std::clamp((c.bank - s.bank) / p.bank_time_constant_s, -p.max_roll_rate_rps,
                      p.max_roll_rate_rps);
  d.dgamma = (c.gamma - s.gamma) / p.climb_time_constant_s;
  return d;
}

FixedWingState advance(const FixedWingState& s, const Deriv& d, double h) {
  FixedWingState o;
  o.pos = s.pos + h * d.dpos;
  o.airspeed = s.airspeed + h * d.dv;
  o.heading = s.heading + h * d.dchi;
  o.gamma = s.gamma + h * d.dgamma;
  o.bank = s.bank + h * d.dphi;
  return o;
}

}  // namespace

double fixedwing_turn_rate(const FixedWingParams& p, const FixedWingState& s) {
  const double v = std::max(s.airspeed, 0.1);
  return std::clamp(kGravity * std::tan(s.bank) / v, -p.max_turn_rate_rps, p.max_turn_rate_rps);
}

Eigen::Vector3d fixedwing_velocity(const FixedWingState& s) {
  const double cg = std::cos(s.gamma);
  return s.airspeed * Eigen::Vector3d(cg * std::cos(s.heading), cg * std::sin(s.heading),
                                      std::sin(s.gamma));
}

FixedWingCommand clamp_command(const FixedWingParams& p, const FixedWingState& s,
                               const FixedWingCommand& raw) {
  FixedWingCommand c;
  c.airspeed = std::clamp(raw.airspeed, p.min_speed_mps, p.max_speed_mps);
  // Bank limit at the lower of current and commanded airspeed keeps the
  // coordinated turn rate g tan(phi) / V under the turn-rate limit.
  const double lim = p.bank_limit(std::max(std::min(s.airspeed, c.airspeed), p.min_speed_mps));
  c.bank = std::clamp(raw.bank, -lim, lim);
  // Climb no steeper than the thrust can hold at the commanded airspeed.
  const double dr = 0.5 * kAirDensity * c.airspeed * c.airspeed * p.drag_coefficient * p.wing_area_m2;
  const double sustain = std::asin(std::clamp((p.max_thrust_n - dr) / (p.mass_kg * kGravity), -1.0, 1.0));
  const double climb = std::min(p.max_climb_angle_rad, std::max(0.0, sustain));
  c.gamma = std::clamp(raw.gamma, -p.max_descent_angle_rad, climb);
  return c;
}

void fixedwing_step(const FixedWingParams& p, const PhysicsFlags& f, FixedWingState& s,
                    const FixedWingCommand& c, double dt) {
  const Deriv k1 = deriv(p, f, s, c);
  const Deriv k2 = deriv(p, f, advance(s, k1, 0.5 * dt), c);
  const Deriv k3 = deriv(p, f, advance(s, k2, 0.5 * dt), c);
  const Deriv k4 = deriv(p, f, advance(s, k3, dt), c);
  const double h = dt / 6.0;
  s.pos += h * (k1.dpos + 2 * k2.dpos + 2 * k3.dpos + k4.dpos);
  s.airspeed += h * (k1.dv + 2 * k2.dv + 2 * k3.dv + k4.dv);
  s.heading = std::remainder(s.heading + h * (k1.dchi + 2 * k2.dchi + 2 * k3.dchi + k4.dchi),
                             2.0 * M_PI);
  s.gamma += h * (k1.dgamma + 2 * k2.dgamma + 2 * k3.dgamma + k4.dgamma);
  s.bank += h * (k1.dphi + 2 * k2.dphi + 2 * k3.dphi + k4.dphi);
}

}  // namespace coadm::sim
