// The inputs of one UAV's reward (sim/reward.hpp) taken from a world at its
// last decision, in one place: the world's own rewards use them as they are,
// the prediction network's rewards (rl/predict/predicted_reward.hpp) after a
// predicted motion of the swarm, so both judge the same quantities.
//
//   UAV state     its true position and velocity (+ motion), its body rates
//   goal          its own goal slot at its own current target (LocalView::goal)
//   slot          its true formation slot, true centre + offset (+ slot_shift)
//   distances     to its final goal slot, prev_goal_dist_m given by the caller
//   nearest       the nearest of the obstacles it sensed: the world's answer,
//                 or queried again at the moved position
//   others        the other UAVs present, id order (+ their displacement)
//   arrived, crashed  left false: the caller knows what happened
#pragma once

#include <Eigen/Core>
#include <span>
#include <vector>

#include "sim/reward.hpp"

namespace coadm::sim {

class World;

// A hypothetical motion of the swarm from its state at the last decision.
struct SwarmMotion {
  std::span<const Eigen::Vector3d> displacement;  // (n) per UAV [m]; empty: nobody moves
  Eigen::Vector3d velocity_change = Eigen::Vector3d::Zero();  // of the UAV judged [m/s]
  Eigen::Vector3d slot_shift = Eigen::Vector3d::Zero();       // of its slot [m]
  bool moved() const { return !displacement.empty(); }
};

// UAV uav's reward inputs; the other UAVs' positions are written to others
// (cleared first; no allocation once it holds n - 1) and in.others views it.
RewardInput reward_input(const World& w, int uav, double prev_goal_dist_m,
                         std::vector<Eigen::Vector3d>& others, const SwarmMotion& motion = {});

}  // namespace coadm::sim
