// Normalized actions in [-1, 1]^4 and the airframes' feasible commands.
//   multi-rotor: a0 forward, a1 left velocity (x max speed), a2 up velocity
//                (x max climb rate), all in the heading frame; a3 yaw rate
//                (x max yaw-rate command). The velocity is then clamped to max speed.
//   fixed-wing:  a0 airspeed (-1 -> min, +1 -> max), a1 bank (x bank limit),
//                a2 flight-path angle (+ x max climb, - x max descent), a3 unused.
// Out-of-range values are clipped; NaN counts as 0.
#pragma once

#include <Eigen/Core>
#include <span>

#include "sim/fixedwing.hpp"
#include "sim/multirotor.hpp"
#include "sim/policy.hpp"

namespace coadm::sim {

MultirotorCommand multirotor_command(const MultirotorParams& p, double yaw,
                                     std::span<const float> a);
FixedWingCommand fixedwing_command(const FixedWingParams& p, const FixedWingState& s,
                                   std::span<const float> a);

// The inverse, for planners: the action that flies toward a desired world
// velocity (and, for multi-rotors, yaw rate). For the fixed-wing the result
// stays inside its feasible set: the desired speed is raised to the minimum
// airspeed, the heading change becomes a coordinated turn.
void action_from_velocity(const LocalView& view, const Eigen::Vector3d& vel_world,
                          double yaw_rate, std::span<float> action);

// Clips to [-1, 1] and replaces NaN/Inf by 0; returns how many were bad.
int sanitize_action(std::span<float> a);

}  // namespace coadm::sim
