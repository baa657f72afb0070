// The discrete action set of the value-based baselines (QMIX, MA2D3QN): one
// table, in the normalized action space of sim/actions.hpp, so that the same
// index means the same command on both airframes.
//
//   index k = 3 * m + y,  y = 0, 1, 2: yaw-rate a3 = -0.5, 0, +0.5
//   motion m = 0:           hold (a0 = a1 = a2 = 0)
//   motion m = 1 + 2 d + s: direction d (below) at speed s = 0 (0.5) or 1 (1.0)
//   directions d, unit vectors (a0 forward, a1 left, a2 up) of the heading frame:
//     0 forward              (1, 0, 0)
//     1 forward-left  45 deg (0.707, 0.707, 0)
//     2 forward-right 45 deg (0.707, -0.707, 0)
//     3 left                 (0, 1, 0)
//     4 right                (0, -1, 0)
//     5 forward-up    30 deg (0.866, 0, 0.5)
//     6 forward-down  30 deg (0.866, 0, -0.5)
//   action = (speed * direction, yaw rate)
// 15 motions x 3 yaw rates = 45 actions. Multi-rotor: velocity in the heading
// frame times the maximum speed (clamped to it), yaw rate times the maximum
// yaw-rate command. Fixed-wing: a0 the airspeed between minimum (-1) and
// maximum (+1) so "hold" and the sideways motions fly at the middle airspeed,
// a1 the bank, a2 the flight-path angle; a3 is unused (its three rows give the
// same command). Every row lies in [-1, 1]^4: feasible for both airframes.
#pragma once

#include <array>
#include <span>

#include "sim/policy.hpp"

namespace coadm::rl {

inline constexpr int kDiscreteActions = 45;

// The table, kDiscreteActions rows of sim::kActionDim floats.
std::span<const std::array<float, sim::kActionDim>> discrete_actions();

// The row closest to a (squared distance; ties to the lower index): the
// learners recover the index of the stored action this way.
int nearest_discrete_action(std::span<const float> a);

}  // namespace coadm::rl
