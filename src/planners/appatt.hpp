// APPATT: autonomous path planning by tangent intersection and target
// guidance on an elliptical tangent graph (Liu et al.), one of the paper's
// classical baselines (DESIGN.md section 3).
//
// Per UAV and decision, in the x-y plane at its flight altitude:
//  1. Local map: every sensed obstacle becomes a keep-out ellipse, inflated by
//     threat margin + body radius + inflation_margin_m (+ a turn allowance for
//     the fixed-wing). Cylinders and spheres give circles (spheres their cross
//     section in the flight band); a yawed box gives the ellipse enclosing its
//     inflated rectangle, axes along the box axes, semi-axes sqrt(2) x the
//     inflated half sizes; a mesh its bounding box treated the same way.
//  2. Plan (plan_tangent_path): head straight for the target (the own goal
//     slot, so each UAV plans the swarm's path shifted by its formation
//     offset). When the segment is blocked, take the two tangents from the
//     current point to the first blocking ellipse, keep the side with the
//     shorter length current -> tangent point -> target (target guidance; the
//     length is taken via the intersection of the tangents from the current
//     point and from the target on that side when they meet, the "tangent
//     intersection", so a side that must still wrap round the ellipse is not
//     mistaken for a short one), push the tangent point slightly outward and
//     repeat from it, at most max_expansions times. A tangent segment that
//     runs into another ellipse makes that ellipse part of the obstacle group
//     on that side, and the tangent to the whole group is taken instead
//     (overlapping inflated trees). A tangent point back at an earlier
//     waypoint is refused (no cycling in a pocket between ellipses). Two
//     biases for a flying UAV: the first turn costs speed x angle x the
//     airframe's turn time, and leaving the side of an obstacle that the last
//     plan took costs switch_cost_s (hysteresis against flip-flopping).
//  3. Smooth the polyline (up to a horizon) with a clamped uniform cubic
//     B-spline and track it: desired velocity toward a look-ahead point on the
//     spline (drawn in while the chord to it crosses an ellipse) at cruise
//     speed, slower in turns and, for multi-rotors, near the goal; plus
//     neighbour separation; inside an inflated zone the inward velocity is
//     removed and a push out added (keep-out). Mapped by
//     sim::action_from_velocity; multi-rotors yaw toward their velocity.
//  4. Replan every replan_period decisions, when the goal moves, when the
//     remaining path is blocked by the current map, or when the UAV has drifted
//     from the path.
//
// Plans are kept per UAV inside the policy (indexed by view.uav) and only
// that UAV's view is used: execution stays decentralized. Buffers are reused,
// so a decision allocates nothing once they have grown.
#pragma once

#include <Eigen/Core>
#include <limits>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "core/yaml.hpp"
#include "sim/policy.hpp"

namespace coadm::planners {

using Eigen::Vector2d;

// ---- Geometric core ---------------------------------------------------------

// A keep-out ellipse in the x-y plane.
struct Ellipse {
  Vector2d center = Vector2d::Zero();       // [m]
  double a = 1.0, b = 1.0;                  // semi-axes along the ellipse's own x, y [m], > 0
  double cos_angle = 1.0, sin_angle = 0.0;  // rotation of its own x axis from world x

  static Ellipse make(const Vector2d& center, double a, double b, double angle_rad = 0.0);
  static Ellipse circle(const Vector2d& center, double r) { return make(center, r, r); }

  // Normalized coordinates, in which the ellipse is the unit circle.
  Vector2d to_unit(const Vector2d& p) const;
  Vector2d from_unit(const Vector2d& u) const;
  // |to_unit(p)|: < 1 inside, 1 on the boundary, > 1 outside.
  double level(const Vector2d& p) const { return to_unit(p).norm(); }
  bool contains(const Vector2d& p) const { return to_unit(p).squaredNorm() < 1.0; }
  // The same ellipse with both semi-axes times s (about its centre).
  Ellipse scaled(double s) const;
  // Outward normal (unnormalized gradient of the implicit function) at p.
  Vector2d gradient(const Vector2d& p) const;
};

// The two tangent points on e seen from the external point p: left is on the
// left of the line from p to the centre, right on its right. False (and the
// outputs untouched) when p is inside or on the ellipse.
bool ellipse_tangent_points(const Ellipse& e, const Vector2d& p, Vector2d& left, Vector2d& right);

// Where the segment p -> q first enters e, as the fraction t in [0, 1] of the
// way (0 when p is inside); infinity when it does not enter (touching the
// boundary does not count).
double segment_ellipse_entry(const Ellipse& e, const Vector2d& p, const Vector2d& q);
inline bool segment_hits_ellipse(const Ellipse& e, const Vector2d& p, const Vector2d& q) {
  return segment_ellipse_entry(e, p, q) <= 1.0;
}

struct TangentPlanParams {
  int max_expansions = 8;      // tangent points added at most (path has <= this + 2 points)
  double push_frac = 0.1;      // tangents to the ellipse scaled by (1 + this); tangent point
                               // then pushed out radially by another (1 + this)
  int max_group = 6;           // ellipses merged into one obstacle group on a side at most
  double turn_cost_s = 0.0;    // first expansion: + this * |velocity| * turn angle [s] to a side
  double switch_cost_m = 0.0;  // + this [m] to the side of an obstacle other than the one the
                               // previous plan passed it on
};

// What a replan knows of the UAV's motion and its last plan. Both only bias
// the choice of side (through turn_cost_s and switch_cost_m); without them
// the shorter side wins.
struct TangentPlanHint {
  Vector2d velocity = Vector2d::Zero();  // [m/s]
  std::span<const Vector2d> previous;    // last plan's polyline (empty: none)
};

// The tangent path from start to goal around the ellipses, written into out
// (cleared first): start, tangent points..., goal. Ellipses that contain the
// start are ignored (no tangent exists from inside; see shrink_to_exclude).
// Returns true when every segment is free, false when the expansions ran out
// or no side could be taken (the last segment then goes straight to the goal).
bool plan_tangent_path(const Vector2d& start, const Vector2d& goal,
                       std::span<const Ellipse> ellipses, const TangentPlanParams& p,
                       std::vector<Vector2d>& out, const TangentPlanHint& hint = {});
std::vector<Vector2d> plan_tangent_path(const Vector2d& start, const Vector2d& goal,
                                        std::span<const Ellipse> ellipses,
                                        const TangentPlanParams& p = {},
                                        const TangentPlanHint& hint = {});

// Shrinks every ellipse that contains one of the points just enough (factor
// `keep` of the smallest level) that both points lie outside it: a UAV that
// has entered an inflated zone plans out of it instead of ignoring it.
void shrink_to_exclude(std::span<Ellipse> ellipses, const Vector2d& p, const Vector2d& q,
                       double keep = 0.95);

// Samples the clamped uniform cubic B-spline of a control polygon (end points
// tripled, so the curve starts at the first and ends at the last control
// point, tangent to the end segments): samples_per_span points per span,
// (n + 1) * samples_per_span + 1 in all for n >= 2 control points. out is
// cleared first; one control point gives one sample.
void sample_bspline(std::span<const Vector2d> control, int samples_per_span,
                    std::vector<Vector2d>& out);
std::vector<Vector2d> sample_bspline(std::span<const Vector2d> control, int samples_per_span);

// ---- Policy -----------------------------------------------------------------

// Distances scale with the airframe: look-ahead and control spacing are given
// in seconds of cruise flight, the fixed-wing turn allowance as a fraction of
// its minimum turn radius at cruise speed.
struct AppattParams {
  // Local map.
  double inflation_margin_m = 0.1;  // clearance added to threat margin + body radius [m];
                                    // larger is safer but closes gaps between obstacles
  double turn_allowance = 0.0;      // fixed-wing: extra inflation / turn radius at cruise [-];
                                    // off: it closes the gaps of fixed-wing forests and ruins
  // Tangent planning.
  double tangent_push = 0.1;   // push fraction of the tangent points (TangentPlanParams)
  int max_expansions = 8;      // tangent points per plan; more is slower, too few
                               // leaves the far part of the path unplanned
  int max_group = 6;           // ellipses merged into one group per side
  double turn_cost = 1.0;      // side choice: + this * speed * first turn angle * the
                               // airframe's turn time (fixed-wing 1 / max turn rate,
                               // multi-rotor 1 / velocity gain) [-]
  double switch_cost_s = 1.0;  // side choice: + this * cruise [m] for leaving the side
                               // the previous plan passed an obstacle on [s of cruise]
  // Smoothing.
  double control_spacing_s = 0.5;  // max B-spline control-point spacing [s of cruise];
                                   // smaller hugs the polyline (less corner cutting)
  int spline_samples = 4;          // B-spline samples per span
  double horizon_ranges = 2.0;     // length of the smoothed path [sensing ranges]
  // Tracking.
  double look_ahead_s = 1.0;   // look-ahead distance [s of cruise]; larger is smoother,
                               // smaller follows the path more tightly
  double cruise_frac = 0.8;    // cruise speed / max speed
  double turn_slowdown = 1.0;  // speed x max(0.4, 1 - this * (1 - cos(turn))), turn
                               // = angle from the velocity to the desired direction [-]
  double arrive_gain = 0.8;    // multi-rotor: speed <= this * goal distance [1/s]
  double altitude_gain = 1.0;  // climb rate per altitude error [1/s]
  double yaw_gain = 1.0;       // multi-rotor: yaw rate per heading error [1/s]
  // Replanning.
  int replan_period = 5;            // [decisions]; 1 replans at every decision
  double replan_deviation_s = 1.0;  // replan when this far from the path [s of cruise]
  // Neighbour separation.
  double separation_frac = 0.3;       // separation radius (surface gap) / formation spacing [-];
                                      // larger pushes neighbours into obstacles in tight places
  double separation_gain = 1.0;       // push at zero distance / cruise speed [-]
  double separation_horizon_s = 1.0;  // closest approach predicted this far ahead [s]
  // Keep-out (the map has priority over separation and tracking).
  double keep_out_gain = 2.0;  // inside an inflated zone: no inward velocity, and an
                               // outward push of this * cruise * depth (1 - level) [-]

  // Reads the keys above (absent keys keep their defaults); range errors name key and value.
  void read(YamlMap& m);
  // The planner's parameters for an airframe at cruise speed [m/s].
  TangentPlanParams tangent(const sim::AirframeParams& af, double cruise) const;
};

class AppattPolicy : public sim::Policy {
 public:
  explicit AppattPolicy(AppattParams p = {}) : p_(p) {}
  std::string name() const override { return "appatt"; }
  void configure(const sim::PolicySpec& spec) override;
  void reset(int uav, std::span<float> recurrent) override;
  void act(const sim::Observation& obs, std::span<float> recurrent,
           std::span<float> action) override;

  const AppattParams& params() const { return p_; }
  // Replans so far, summed over UAVs (kept across reset), for tests and benchmarks.
  int64_t replans() const;

  // One UAV's plan and the buffers it reuses.
  struct UavPlan {
    std::vector<Ellipse> ellipses;                   // the local map of the last decision
    std::vector<Vector2d> polyline;                  // tangent path, start .. goal [m]
    std::vector<Vector2d> previous;                  // the polyline before the last replan [m]
    std::vector<Vector2d> control;                   // densified, truncated to the horizon [m]
    std::vector<Vector2d> path;                      // B-spline samples [m]
    std::vector<double> arc;                         // arc length at each sample [m]
    Eigen::Vector3d goal = Eigen::Vector3d::Zero();  // goal the plan was made for [m]
    bool valid = false;                              // a plan exists
    bool reaches_goal = false;  // the smoothed path ends at the goal (not truncated)
    int age = 0;                // decisions since the plan was made
    size_t progress = 0;        // sample segment the UAV was last projected onto
    int64_t replans = 0;        // plans made for this UAV (kept across reset)
  };
  const UavPlan& plan(int uav) const { return plans_[static_cast<size_t>(uav)]; }

 private:
  void replan(const sim::LocalView& v, UavPlan& pl) const;
  bool remaining_blocked(const UavPlan& pl) const;

  AppattParams p_;
  std::vector<UavPlan> plans_;
};

// The planner with parameters from a YAML file (empty: defaults).
std::unique_ptr<sim::Policy> make_appatt(const std::string& params_file);

}  // namespace coadm::planners
