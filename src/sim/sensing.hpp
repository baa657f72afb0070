// What each UAV senses at a decision (sim/observation.hpp has the layout):
// its own state with sensor noise, the obstacles within sensing range and the
// nearest of them, the range finder, its neighbours from the packets it holds
// (sim/comm.hpp), its own estimate c_i of the formation centre and its target
// waypoint, switched by that estimate. The result is UAV i's LocalView and its
// encoded local observation.
//
//   Sensing sensing(cfg, layout, n);          // buffers sized once
//   sensing.sense(i, advance, state, scenario, offsets, comm, noise_rng, features_i);
//   const LocalView& v = sensing.view(i);
//
// sense() allocates nothing once the buffers have grown to the scenario's
// obstacle counts. Noise is drawn from the given generator in a fixed order
// (own state, obstacle points, rays), so a seeded world is reproducible.
#pragma once

#include <Eigen/Core>
#include <span>
#include <utility>
#include <vector>

#include "core/rng.hpp"
#include "geometry/geometry.hpp"
#include "sim/comm.hpp"
#include "sim/config.hpp"
#include "sim/observation.hpp"
#include "sim/policy.hpp"
#include "sim/scenario.hpp"

namespace coadm::sim {

struct WorldState;

class Sensing {
 public:
  // cfg must outlive this object (the views point at its airframe).
  Sensing(const WorldConfig& cfg, const ObsLayout& layout, int n_uav);

  // UAV i senses the world at state.time_s and writes its observation
  // (layout.size floats) to features. Reads the true kinematics and status of
  // state; writes state.centre_estimate[i] and, when advance_waypoint (at a
  // decision, not at reset), moves state.waypoint[i] on once c_i is within
  // episode.waypoint_radius_m of its current target.
  void sense(int i, bool advance_waypoint, WorldState& state, const Scenario& scenario,
             std::span<const Eigen::Vector3d> offsets, const CommNetwork& comm, Rng& noise,
             std::span<float> features);

  // UAV i's view at its last sense().
  const LocalView& view(int i) const { return views_[static_cast<size_t>(i)]; }
  // Ground truth: the nearest obstacle among those UAV i sensed, from its true
  // position (obstacle < 0: none within sensing range).
  const geom::Nearest& nearest(int i) const { return nearest_[static_cast<size_t>(i)]; }

 private:
  const WorldConfig* cfg_;
  const ObsLayout* layout_;
  int n_ = 0;
  std::vector<LocalView> views_;                       // (n)
  std::vector<std::vector<NeighbourInfo>> nbrs_;       // (n) x k capacity
  std::vector<std::vector<float>> ranges_;             // (n) x R
  std::vector<std::vector<Eigen::Vector3d>> ray_world_;  // (n) x R
  std::vector<std::vector<int>> sensed_;               // (n) obstacle ids in range
  std::vector<geom::Nearest> nearest_;                 // (n)
  std::vector<std::vector<LocalView::ObstaclePoint>> near_obs_;  // (n) x obstacle_features
  std::vector<LocalView::ObstaclePoint> scratch_obs_;
  std::vector<std::pair<double, int>> scratch_nbr_;
};

}  // namespace coadm::sim
