// Fixed-wing: 3-D point mass in coordinated turns.
//
// State: position p [m] (ENU), airspeed V [m/s], heading chi [rad] (from +x
// east, counter-clockwise), flight-path angle gamma [rad], bank phi [rad].
//   dp/dt     = V (cos g cos chi, cos g sin chi, sin g)
//   dV/dt     = (T - D) / m - g sin gamma,   D = 1/2 rho V^2 Cd S
//   dchi/dt   = g tan(phi) / V, clamped to the turn-rate limit
//   dphi/dt   = (phi_c - phi) / tau_phi, clamped to the roll-rate limit
//   dgamma/dt = (gamma_c - gamma) / tau_gamma
// Thrust T comes from a first-order airspeed loop (time constant tau_V),
// limited to [-max_brake, max_thrust]. Commands are clamped into the
// envelope: V_c in [V_min, V_max], |phi_c| <= bank limit (which keeps the
// turn rate under 25 deg/s), gamma_c within the climb/descent limits and to
// what the thrust can sustain. It cannot hover or stop.
#pragma once

#include <Eigen/Core>

#include "sim/airframe.hpp"

namespace coadm::sim {

struct FixedWingState {
  Eigen::Vector3d pos = Eigen::Vector3d::Zero();  // [m]
  double airspeed = 0.0;  // V [m/s]
  double heading = 0.0;   // chi [rad]
  double gamma = 0.0;     // flight-path angle [rad]
  double bank = 0.0;      // phi [rad]
};

struct FixedWingCommand {
  double airspeed = 0.0;  // [m/s]
  double bank = 0.0;      // [rad]
  double gamma = 0.0;     // [rad]
};

// Clamps a command into the airframe's feasible set at the current state.
FixedWingCommand clamp_command(const FixedWingParams& p, const FixedWingState& s,
                               const FixedWingCommand& raw);

// One RK4 step (commands held).
void fixedwing_step(const FixedWingParams& p, const PhysicsFlags& flags, FixedWingState& s,
                    const FixedWingCommand& cmd, double dt);

// Heading rate for the state [rad/s] (after the turn-rate clamp).
double fixedwing_turn_rate(const FixedWingParams& p, const FixedWingState& s);
Eigen::Vector3d fixedwing_velocity(const FixedWingState& s);

}  // namespace coadm::sim
