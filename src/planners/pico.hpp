// PICO baseline: decentralized receding-horizon trajectory optimization whose
// formation term is a graph formation-similarity distance (DESIGN.md section 3).
//
// Each UAV, at every decision (or every replan_every decisions), optimizes its
// own plan over a horizon of H segments of dt_h seconds and flies the first
// command. Neighbours are predicted with constant velocity from the view (their
// data age included). The plan's decision variables are, per segment k:
//   multi-rotor: the commanded world velocity u_k (3 numbers, box bounds
//                |u_x|, |u_y| <= v_max, |u_z| <= max climb rate);
//   fixed-wing:  heading rate w_k, airspeed s_k and climb rate vz_k, bounded by
//                the airframe (|w| <= 25 deg/s, 6 <= s <= 8.33 m/s), so every
//                plan is flyable (it cannot stop or turn on the spot).
// Positions: p_{k+1} = p_k + dt_h * v_k with v_k the segment's mean velocity.
// Multi-rotor: the velocity loop as a first-order lag of time constant tau from
// the current velocity, v_k = u_k + (x_k - u_k) b, x_{k+1} = u_k + (x_k - u_k) a,
// a = exp(-dt_h / tau), b = tau (1 - a) / dt_h, x_0 = current velocity.
// Fixed-wing: v_k = s_k (cos psi_k, sin psi_k) + vz_k z with the mid-segment
// heading psi_k = psi_0 + dt_h (sum_{l<k} w_l + w_k / 2).
//
// Cost (all terms dimensionless; K = segment ends k = 1..H at t_k = k dt_h,
// M = ends and segment mid-points, q_jk = neighbour j predicted at t_k):
//   (P1) J = w_formation * phi * mean_{k in K} F(p_k, q_.k)          formation
//   (P2)   + w_obstacle  * mean_{x in M} [sum_o h(c_o(x)) + h(z - body - min_altitude)
//                                         + h(max_altitude - body - z)]
//   (P3)   + w_threat    * mean_{x in M} sum_o b(max(0, -c_o(x) / m_o))  threat zones
//   (P4)   + w_separation * mean_{k in K} sum_j h_sep(|p_k - q_jk| - 2 body)
//   (P5)   + w_smooth    * mean_k |u_k - u_{k-1}|^2 / v_max^2  (u_{-1} = current velocity)
//   (P6)   + w_progress  * mean_{k in K} ph(|p_k - c_k| / R)             progress
//   (P7)   + w_speed     * mean_k max(0, |u_k| / v_max - 1)^2           (multi-rotor)
// with
//   F       formation_similarity_cost (below) of self + neighbours against their
//           formation offsets (formation_offsets[id]);
//   phi     = min(1, |g - p_0| / (formation_fade R)): the formation term fades out
//           near the goal slot g, where the slots themselves restore the shape (a
//           translation-invariant term only adds inertia there);
//   c_o(x)  = signed distance to obstacle o - body radius - threat margin m_o;
//   h(c)    = max(0, (d_safe - c) / d_safe)^2, d_safe = safe_frac * spacing; h_sep
//           likewise with d_sep = separation_frac * spacing; the spacing is the
//           smallest distance between two formation offsets;
//   b(e)    = e^2 / (1 - 0.9 e) for the threat-zone penetration e (1 at contact,
//           where b = 10; continued linearly beyond; m_o at least the body radius);
//   R       = v_cruise T, the cruise reach of the horizon;
//   c_k     = p_0 + min(|g - p_0|, v_cruise t_k) (g - p_0) / |g - p_0|, where a UAV
//           flying straight to its goal at cruise speed would be at t_k. Scoring
//           every segment end (not just the last) keeps a plan from deferring its
//           return; cruise (not max) speed leaves headroom to catch up, and the
//           carrots damp the common drift the translation-invariant F cannot see;
//   ph(e)   = sqrt(e^2 + 0.05^2) - 0.05, a pseudo-Huber penalty (linear pull).
// Fixed-wing near the goal: with the goal within R, P6 becomes ph(min_k |p_k - g| / R)
// (it cannot stop: it must pass through the goal); with the goal deeper than
// go_around_frac * spacing inside one of its tightest turning circles (radius
// v_min / w_max, unreachable by turning) the carrots lead straight ahead
// (go-around) until it is outside.
//
// The gradient is analytic; the solver (NLopt, default LD_LBFGS) starts from
// the best of the previous plan shifted by one decision and a fan of seed
// plans (constant-velocity plans fanned about the goal direction for the
// multi-rotor, constant-turn-rate plans for the fixed-wing, each at cruise and at
// a slow speed), which keeps it out of most local minima in front of obstacles
// and breaks the left/right symmetry there. The solver stops after max_evals
// evaluations (deterministic); max_time_ms adds an optional wall-clock cap.
#pragma once

#include <Eigen/Core>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "core/yaml.hpp"
#include "planners/common.hpp"
#include "sim/policy.hpp"

namespace nlopt {
class opt;
}

namespace coadm::planners {

// Most points in one formation-similarity evaluation (self + 15 neighbours);
// more neighbours are dropped farthest first.
inline constexpr int kMaxFormationPoints = 16;

// Formation-similarity distance between an actual and a desired formation of
// n <= 16 points (point i of one matches point i of the other; n < 2 gives 0):
//   d_ij = |x_i - x_j|,  mu = mean_{i<j} d_ij,  r_ij = d_ij / mu
//   A_ij = exp(-r_ij^2 / sigma^2) (i != j),  A_ii = 0,  D = diag(sum_j A_ij)
//   L = I - D^-1/2 A D^-1/2                     (normalized graph Laplacian)
//   F(x, y) = || L(x) - L(y) ||_F^2             (squared Frobenius norm)
// L depends on the points only through the ratios d_ij / mu, so F is invariant
// to translation, rotation, reflection and uniform scale of either formation;
// it is 0 when the two are similar and at most 2 n (n - 1) otherwise.
// sigma (> 0, dimensionless) sets how fast an edge weight falls with relative
// distance: small sigma weights only the nearest pairs.
double formation_similarity_cost(std::span<const Eigen::Vector3d> actual,
                                 std::span<const Eigen::Vector3d> desired);
// The same with an explicit sigma; when grad_actual is not empty (n entries)
// it receives dF/dx_i for every actual point.
double formation_similarity_cost(std::span<const Eigen::Vector3d> actual,
                                 std::span<const Eigen::Vector3d> desired, double sigma,
                                 std::span<Eigen::Vector3d> grad_actual);

struct PicoParams {
  // --- Horizon ---
  int segments = 6;                 // H, plan segments (more: finer plans, slower)
  double horizon_range_frac = 1.0;  // T = frac * sensing range / max speed [s]
                                    //   (2.4 s multi-rotor, 4.8 s fixed-wing at defaults)
  int replan_every = 1;             // decisions between optimizations (>1: cheaper, staler)
  // --- Cost weights (dimensionless, see the header comment) ---
  double w_formation = 6.0;    // formation similarity
  double w_obstacle = 10.0;    // obstacles and ground
  double w_threat = 100.0;     // obstacles' threat zones (barrier, 10 w_threat at contact)
  double w_separation = 30.0;  // neighbours
  double w_smooth = 0.2;       // change of velocity
  double w_progress = 3.0;     // distance to the goal slot
  double w_speed = 20.0;       // multi-rotor speed over max
  // --- Shapes ---
  double formation_fade = 1.0;    // formation weight x min(1, |g - p_0| / (fade * R)): near the
                                  //   goal the slots restore the shape; 0: no fading
  double sigma = 1.0;             // Laplacian edge-weight width, relative to the mean distance
  double safe_frac = 0.2;         // d_safe = frac * spacing beyond the threat margin
  double separation_frac = 0.35;  // d_sep = frac * spacing between bodies
  double cruise_frac = 0.85;      // v_cruise = frac * max speed
  double min_altitude_m = 2.0;    // ground clearance below which the ground term grows [m]
  double go_around_frac = 0.5;    // fixed-wing: fly on while the goal is deeper than this x spacing
                                  //   inside a tightest turning circle (unreachable by turning)
  double yaw_gain = 1.0;          // multi-rotor: yaw rate toward the velocity [1/s]
  double velocity_tau_s = 0.5;    // multi-rotor: velocity-loop lag in the prediction [s] (0: none)
  // --- Solver ---
  std::string algorithm = "LD_LBFGS";  // NLopt local algorithm (LD_* use the gradient)
  int max_evals = 40;                  // objective evaluations per optimization
  double max_time_ms = 0.0;            // wall-clock cap per optimization; 0: none
                                       //   (a time cap makes rollouts machine-dependent)
  double xtol_rel = 1e-4;              // relative step tolerance
  // Seed plans compared (one evaluation each) before the solver starts from the best
  // of them and the warm start: a fan of seed_fan constant-velocity (multi-rotor)
  // or constant-turn-rate (fixed-wing) plans, once at cruise speed and, when
  // seed_slow_frac > 0, once slow. More: fewer local minima, slower.
  int seed_fan = 9;             // fan members (1: toward the goal only)
  double seed_fan_deg = 120.0;  // multi-rotor: half-width of the heading fan [deg]
  double seed_slow_frac = 0.4;  // slow copies: this x cruise (fixed-wing: min speed); 0: none

  void read(YamlMap& m);
};

class PicoPolicy : public sim::Policy {
 public:
  explicit PicoPolicy(PicoParams p = {});
  ~PicoPolicy() override;
  std::string name() const override { return "pico"; }
  void configure(const sim::PolicySpec& spec) override;
  void reset(int uav, std::span<float> recurrent) override;
  void act(const sim::Observation& obs, std::span<float> recurrent,
           std::span<float> action) override;

  const PicoParams& params() const { return p_; }
  // Number of decision variables of a plan (3 H).
  int plan_size() const { return 3 * p_.segments; }
  // The objective the solver minimizes for the view's UAV, at plan x
  // (plan_size() numbers, layout as in the header comment); grad, when not
  // empty, receives dJ/dx. For tests and analysis.
  double evaluate_plan(const sim::LocalView& view, std::span<const double> x,
                       std::span<double> grad);
  // The last plan of a UAV (empty before its first decision).
  std::span<const double> plan(int uav) const;
  // Solver runs that ended with an NLopt failure (the best plan seen is used).
  int64_t solver_failures() const { return solver_failures_; }
  int64_t evaluations() const { return evaluations_; }

  struct Problem;

 private:
  void prepare(const sim::LocalView& v);
  double cost(const double* x, double* grad);
  static double nlopt_objective(unsigned n, const double* x, double* grad, void* data);
  int seed_count() const;
  void seed_plan(int which, std::vector<double>& x) const;
  void shift_plan(std::vector<double>& x, double dt) const;
  void command(const sim::LocalView& v, const std::vector<double>& x,
               std::span<float> action) const;

  struct Memory {
    std::vector<double> plan;  // last plan (plan_size())
    bool has_plan = false;
    int since_replan = 0;  // decisions since the last optimization
  };

  PicoParams p_;
  int algorithm_ = 0;           // nlopt::algorithm
  std::vector<Memory> memory_;  // per UAV
  std::unique_ptr<Problem> prob_;
  std::unique_ptr<nlopt::opt> opt_;
  std::vector<double> x_, lb_, ub_, best_x_;
  double best_f_ = 0.0;
  int64_t solver_failures_ = 0, evaluations_ = 0;
};

// The PICO policy with parameters from a YAML file (empty: defaults).
std::unique_ptr<sim::Policy> make_pico(const std::string& params_file);

}  // namespace coadm::planners
