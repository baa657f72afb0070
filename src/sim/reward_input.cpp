#include "sim/reward_input.hpp"

#include "core/error.hpp"
#include "sim/world.hpp"

namespace coadm::sim {

using Eigen::Vector3d;

RewardInput reward_input(const World& w, int uav, double prev_goal_dist_m, std::vector<Vector3d>& others,
                         const SwarmMotion& motion) {
  const int n = w.n_uav();
  COADM_CHECK(uav >= 0 && uav < n, "reward_input: no such UAV");
  COADM_CHECK(!motion.moved() || motion.displacement.size() == static_cast<size_t>(n),
              "reward_input: the motion must displace every UAV");
  const WorldState& s = w.state();
  const auto ui = static_cast<size_t>(uav);
  const LocalView& view = w.observation(uav).view;
  RewardInput in;
  in.pos = s.pos[ui];
  in.vel = s.vel[ui];
  if (motion.moved()) {
    in.pos += motion.displacement[ui];
    in.vel += motion.velocity_change;
  }
  in.omega = s.omega[ui];
  in.goal = view.goal;
  in.slot = w.slot(uav) + motion.slot_shift;
  in.prev_goal_dist_m = prev_goal_dist_m;
  in.goal_dist_m = (w.final_goal(uav) - in.pos).norm();
  if (!motion.moved()) {
    in.nearest = w.nearest_obstacle(uav);
  } else if (view.field && !view.sensed_obstacles.empty()) {
    in.nearest = view.field->nearest(in.pos, view.sensed_obstacles);
    if (in.nearest.distance > view.sensing_range) in.nearest = geom::Nearest{};
  }
  others.clear();
  for (int j = 0; j < n; ++j) {
    if (j == uav || !w.uav_present(j)) continue;
    const auto uj = static_cast<size_t>(j);
    others.push_back(motion.moved() ? Vector3d(s.pos[uj] + motion.displacement[uj]) : s.pos[uj]);
  }
  in.others = others;
  return in;
}

}  // namespace coadm::sim
