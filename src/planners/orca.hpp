// ORCA-3D: optimal reciprocal collision avoidance in 3-D velocity space
// (van den Berg, Guy, Lin, Manocha, "Reciprocal n-body collision avoidance",
// ISRR 2009; the RVO2-3D library). Implemented here from the paper.
//
// Per UAV and decision:
//  1. Preferred velocity: toward the own goal slot (view.goal) at cruise speed,
//     blended with formation keeping toward view.slot. When the straight way
//     is blocked by a sensed obstacle within sensing range, the direction is
//     replaced by the best free tangent to the obstacles' inflated footprints
//     (discs, rectangles; a local "visibility" guidance: ORCA alone stops in
//     front of an obstacle met head-on, its well-known local minimum).
//  2. One ORCA half-space per neighbour: the velocity obstacle of the
//     neighbour (combined radius, time horizon tau) truncated at tau; u is the
//     smallest change of the relative velocity that leaves it, and the UAV
//     takes half of it (reciprocity): { v : (v - (v_A + u/2)) . n >= 0 }.
//     A hovering neighbour, or one parked at its final slot (it does not
//     avoid), gets up to all of u instead.
//  3. One half-space per sensed obstacle (full responsibility): vertical
//     cylinders and spheres through their exact velocity obstacle (horizon
//     tau_obs), boxes beside the UAV through the tangent legs of their
//     inflated footprint and the cut-off below; other shapes through the
//     closest point, v . n >= -clearance / tau_obs with n the unit normal
//     away from the obstacle. Plus the ground plane and the airframe's climb
//     and descent limits. These planes are hard constraints.
//  4. The velocity closest to preferred inside every half-space and the speed
//     ball |v| <= v_max: the incremental LP of RVO2-3D (1-D, 2-D, 3-D
//     programs, Seidel-style, planes taken in their given order rather than
//     shuffled so that rollouts stay deterministic); when infeasible, the
//     velocity that minimizes the largest violation of the neighbour planes
//     while keeping the hard planes.
//  5. sim::action_from_velocity maps it to the action; the fixed-wing's
//     feasible set (6.0 .. 8.33 m/s, 25 deg/s) is applied there. The
//     fixed-wing cannot take an answer slower than 6 m/s (most often "stop"):
//     that one is replaced by the least-violating heading at 6 m/s.
//
// Symmetric head-on encounters (relative velocity exactly along the line of
// centres) have no preferred side in 3-D; both ORCA and the guidance then
// pass on the right ("right-hand rule": the side relative_position x up),
// which is consistent for both UAVs and keeps the half-spaces reciprocal.
#pragma once

#include <Eigen/Core>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "core/yaml.hpp"
#include "planners/common.hpp"
#include "sim/policy.hpp"

namespace coadm::planners {

// ---- The linear program --------------------------------------------------

// Half-space { v : (v - point) . normal >= 0 } of velocity space; normal is
// a unit vector [m/s].
struct Plane {
  Vector3d point = Vector3d::Zero();
  Vector3d normal = Vector3d::UnitX();
};

struct OrcaLpResult {
  Vector3d velocity = Vector3d::Zero();  // [m/s]
  bool feasible = true;  // false: the fallback (least-violation) program answered
};

// The velocity closest to preferred within |v| <= max_speed and every plane.
// If no such velocity exists, the one that minimizes the largest violation
// (signed distance to the wrong side) over planes[n_hard..], keeping planes
// [0, n_hard) as hard constraints (when those alone are infeasible too, all
// planes are relaxed). scratch is reused storage for the fallback program
// (no allocation once it has grown). max_speed > 0.
OrcaLpResult solve_orca_lp(std::span<const Plane> planes, double max_speed,
                           const Vector3d& preferred, size_t n_hard, std::vector<Plane>& scratch);
// Convenience form for tests and tools: all planes soft, own scratch.
Vector3d solve_orca_lp(const std::vector<Plane>& planes, double max_speed, const Vector3d& preferred);

// The ORCA half-space of one moving disc/sphere pair. rel_pos = other - self
// [m], rel_vel = self - other velocity [m/s], combined radius [m], time
// horizon tau [s] (velocity obstacle truncated there), responsibility share
// of the avoidance (0.5 reciprocal, 1 static), step_s: the decision period
// used when already overlapping (leave within one step). own_vel is the
// UAV's current velocity, the plane's point is own_vel + share * u. A
// relative velocity within head_on_rad of the line of centres (approaching)
// is treated as passing on the right (see the file comment); a tiny minimum
// angle is always applied so the exact head-on case is never degenerate.
Plane orca_plane(const Vector3d& rel_pos, const Vector3d& rel_vel, const Vector3d& own_vel,
                 double radius, double tau, double share, double step_s, double head_on_rad = 0.0);

// ---- Parameters ------------------------------------------------------------

// The per-airframe part of the parameters (the fixed-wing, which cannot stop
// and turns at most 25 deg/s, needs longer horizons than the multi-rotor).
struct OrcaAirframeParams {
  // Neighbour time horizon tau [s]: ORCA plans to stay collision-free with
  // neighbours for tau. Larger reacts earlier and more smoothly but makes
  // the half-spaces tighter in crowds; too small reacts too late for the
  // airframe's response (multi-rotor ~1 s velocity lag, fixed-wing 25 deg/s).
  double time_horizon_s = 3.0;
  // Static-obstacle time horizon tau_obs [s]: approach speed toward an
  // obstacle is limited to clearance / tau_obs. Larger is safer but slower
  // in clutter.
  double obstacle_time_horizon_s = 1.5;
  // Combined radius of a neighbour's velocity obstacle (the centre distance
  // ORCA keeps; collision is at 2 body radii) [m]; 0: 3 body radii (two
  // bodies + one body radius of margin).
  double neighbour_radius_m = 0.0;
  // Cruise speed as a fraction of the airframe's max speed, in (0, 1].
  double cruise_speed_frac = 0.8;
  // Weight of formation keeping (toward view.slot) against the goal
  // direction, >= 0; 0 flies straight to the goal slot.
  double formation_gain = 0.5;
  // Extra clearance of the guidance's tangents beyond threat margin + body [m].
  double detour_margin_m = 0.3;
  // Near the final goal the preferred speed is distance / this [s] (0: no
  // slow-down; the fixed-wing cannot stop and keeps cruise speed).
  double goal_approach_s = 1.5;

  void read(YamlMap m);
};

struct OrcaParams {
  // Multi-rotor: neighbour radius 1.3 m (2 bodies + 0.85 m): its velocity
  // loop lags ~1 s, and parked neighbours do not avoid.
  OrcaAirframeParams multirotor{.time_horizon_s = 3.0,
                                .obstacle_time_horizon_s = 1.5,
                                .neighbour_radius_m = 1.3,
                                .cruise_speed_frac = 0.8,
                                .formation_gain = 0.5,
                                .detour_margin_m = 0.3,
                                .goal_approach_s = 1.5};
  OrcaAirframeParams fixedwing{.time_horizon_s = 5.0,
                               .obstacle_time_horizon_s = 5.0,
                               .neighbour_radius_m = 0.0,
                               .cruise_speed_frac = 0.85,
                               .formation_gain = 0.3,
                               .detour_margin_m = 1.5,
                               .goal_approach_s = 0.0};
  // Multi-rotor yaw rate toward the horizontal velocity: gain x heading error [1/s].
  double yaw_gain = 1.0;
  // A relative velocity within this angle of the line of centres counts as
  // head-on and passes on the right [deg], in [0, 45].
  double head_on_deg = 3.0;
  // Keep at least this height above the ground plane z = 0 (approach speed
  // limited as for obstacles) [m].
  double ground_clearance_m = 1.0;
  // A neighbour slower than this fraction of max speed is taken to not
  // avoid (e.g. parked at its goal): the UAV's share of the avoidance grows
  // linearly from the reciprocal 1/2 at this speed to all of it at rest, in
  // [0, 1]; 0 keeps 1/2 always.
  double static_neighbour_frac = 0.1;
  // A neighbour within this distance of its own final goal slot (known from
  // the formation offsets in the view) counts as parked there and gets no
  // share of the avoidance [m], >= 0; 0 disables.
  double parked_radius_m = 1.0;
  // Fixed-wing: when the program's answer is slower than the minimum
  // airspeed (it cannot stop), replace it by the heading at minimum airspeed
  // that violates the half-spaces least (hard first), instead of only
  // raising the speed along the same direction (false: raise only).
  bool fixedwing_min_speed_repair = true;
  // Use the tangent guidance for blocked preferred directions (off: plain ORCA).
  bool detour = true;

  // Reads the keys of a planner file (top level plus `multirotor:` and
  // `fixedwing:` blocks); ConfigError names the key and value.
  void read(YamlMap& m);
};

// ---- The policy --------------------------------------------------------------

class OrcaPolicy : public sim::Policy {
 public:
  explicit OrcaPolicy(OrcaParams p = {});
  std::string name() const override { return "orca"; }
  void act(const sim::Observation& obs, std::span<float> recurrent, std::span<float> action) override;

  const OrcaParams& params() const { return p_; }
  // The velocity chosen by the last act() (after the LP, before mapping) [m/s].
  const Vector3d& last_velocity() const { return last_vel_; }
  // Whether the last LP was feasible (false: least-violation fallback).
  bool last_feasible() const { return last_feasible_; }
  // The half-spaces of the last act(): [0, last_hard_planes()) obstacles,
  // ground and climb limits, then one per neighbour in range.
  std::span<const Plane> last_planes() const { return planes_; }
  size_t last_hard_planes() const { return last_hard_; }
  // The preferred velocity of the last act() [m/s].
  const Vector3d& last_preferred() const { return last_pref_; }

 private:
  // Obstacle footprints for the guidance, inflated, in x-y: discs and
  // rectangles (centre, cos/sin of yaw, half sizes) [m].
  struct Circle {
    double x, y, r;
  };
  struct Rect {
    double x, y, c, s, hx, hy;
  };
  Vector3d preferred_velocity(const sim::LocalView& v, const OrcaAirframeParams& ap);
  Vector3d detour_direction(const sim::LocalView& v, const OrcaAirframeParams& ap,
                            const Vector3d& dir);
  void add_obstacle_planes(const sim::LocalView& v, const OrcaAirframeParams& ap);
  void add_neighbour_planes(const sim::LocalView& v, const OrcaAirframeParams& ap);
  Vector3d min_speed_repair(const sim::LocalView& v, const Vector3d& vel, const Vector3d& preferred,
                            size_t n_hard) const;

  OrcaParams p_;
  Vector3d last_vel_ = Vector3d::Zero();
  Vector3d last_pref_ = Vector3d::Zero();
  bool last_feasible_ = true;
  size_t last_hard_ = 0;
  // Scratch reused across decisions and UAVs (no allocation in steady state).
  std::vector<ObstaclePoint> obstacles_;
  std::vector<Circle> circles_;
  std::vector<Rect> rects_;
  std::vector<Plane> planes_;
  std::vector<Plane> lp_scratch_;
};

// The ORCA policy with parameters from a YAML file (empty path: defaults).
std::unique_ptr<sim::Policy> make_orca(const std::string& params_file);

}  // namespace coadm::planners
