// What a UAV does once it has reached its goal and is held there
// (episode.done_mode hold or loiter), until the episode ends: a multi-rotor
// flies back into its goal slot and hovers; a fixed-wing, which cannot hover,
// circles the slot at 1.5 times its tightest turn radius (max speed / max turn
// rate) at minimum airspeed, pulled onto that circle and to the slot's height.
#pragma once

#include <Eigen/Core>
#include <span>

#include "sim/policy.hpp"

namespace coadm::sim {

// The world velocity a parked UAV at pos asks for around its goal slot.
Eigen::Vector3d parked_velocity(const AirframeParams& airframe, const Eigen::Vector3d& pos,
                                const Eigen::Vector3d& goal_slot);

// Writes the parked UAV's action (kActionDim floats) from its true state
// (truth: position, velocity, attitude, airspeed and airframe) and its goal slot.
void parked_action(const LocalView& truth, const Eigen::Vector3d& goal_slot, std::span<float> action);

}  // namespace coadm::sim
