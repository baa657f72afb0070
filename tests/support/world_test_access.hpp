// Test hooks into a World, kept out of its public API: what tests need to put
// a world in a state the simulation would reach only by chance.
#pragma once

#include <Eigen/Core>
#include <limits>

#include "core/error.hpp"
#include "sim/world.hpp"

namespace coadm::sim {

struct WorldTestAccess {
  // Moves UAV uav to pos (world [m]), keeping its velocity and attitude; the
  // next decision senses and broadcasts it there.
  static void set_position(World& w, int uav, const Eigen::Vector3d& pos) {
    COADM_CHECK(uav >= 0 && uav < w.n_, "set_position: no such UAV");
    const auto u = static_cast<size_t>(uav);
    if (w.mr_model_) {
      w.state_.mr[u].pos = pos;
    } else {
      w.state_.fw[u].pos = pos;
    }
    w.sync_kinematics(uav, true);
  }

  // Sets UAV uav's dynamic state (position, velocity) to NaN, as a diverged
  // integrator would; the next physics step detects the blow-up.
  static void inject_blowup(World& w, int uav) {
    COADM_CHECK(uav >= 0 && uav < w.n_, "inject_blowup: no such UAV");
    const auto u = static_cast<size_t>(uav);
    const double nan = std::numeric_limits<double>::quiet_NaN();
    if (w.mr_model_) {
      w.state_.mr[u].pos.setConstant(nan);
      w.state_.mr[u].vel.setConstant(nan);
    } else {
      w.state_.fw[u].pos.setConstant(nan);
      w.state_.fw[u].airspeed = nan;
    }
  }
};

}  // namespace coadm::sim
