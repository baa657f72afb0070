// The reference controller of `coadm sim`: fly to the own formation slot at
// the current target with simple potential-field avoidance. It is a sanity
// check of the simulator and the policy interface, not a baseline (the
// baselines live in planners/).
//
// Multi-rotor: desired velocity v = cruise * unit(goal + formation keeping)
//   + sum over sensed obstacles within d0 of k_rep (1/d - 1/d0) (away + a
//     tangential push around obstacles ahead, on the goal side)
//   - repulsion from each neighbour's predicted closest approach within 1 s;
// formation keeping fades and cruise speed drops near obstacles.
// Fixed-wing (cannot stop or sidestep): the heading among 48 that best trades
// goal direction against free distance to inflated obstacle circles.
// The result is clamped to max speed and mapped by action_from_velocity.
#pragma once

#include "sim/policy.hpp"

namespace coadm::sim {

struct PotentialFieldParams {
  double speed_frac = 0.8;      // cruise speed / max speed
  double formation_gain = 0.5;  // weight of the slot-keeping term
  double repulsion_gain = 2.0;  // [m^2/s]
  double influence_m = 0.0;     // d0; 0: 40% of the sensing range
  double yaw_gain = 1.0;        // multi-rotor: yaw rate toward the velocity [1/s]
};

class PotentialFieldPolicy : public Policy {
 public:
  explicit PotentialFieldPolicy(PotentialFieldParams p = {}) : p_(p) {}
  std::string name() const override { return "potential-field"; }
  void act(const Observation& obs, std::span<float> recurrent, std::span<float> action) override;

 private:
  PotentialFieldParams p_;
};

}  // namespace coadm::sim
