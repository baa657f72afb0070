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
// Positions: p_{k+1} = p_k + dt_h * v_k with v_k the segment's velocity
// (multi-rotor: (u_{k-1} + u_k) / 2 with u_{-1} = current velocity, the lag of
// the velocity loop; fixed-wing: s_k (cos psi_k, sin psi_k) + vz_k z with the
// mid-segment heading psi_k = psi_0 + dt_h (sum_{l<k} w_l + w_k / 2)).
//
// Cost (all terms dimensionless; K = segment ends 1..H, M = ends and mid-points):
//   J = w_formation * mean_{k in K} F(p_k, q_{.k})                 formation
//     + w_obstacle  * mean_{x in M} [ sum_o h(c_o(x)) + h(z - body - min_altitude) ]
//     + w_separation * mean_{k in K} sum_j h_sep(|p_k - q_jk| - 2 body)
//     + w_smooth    * mean_k |u_k - u_{k-1}|^2 / v_max^2         (u_{-1} = current velocity)
//     + w_progress  * ph((min_{k in K} |p_k - g| - d*) / R)       progress
//     + w_speed     * mean_k max(0, |u_k| / v_max - 1)^2           (multi-rotor)
// where F is formation_similarity_cost of self + neighbours against their
// formation offsets, c_o(x) = signed distance to obstacle o - body radius -
// threat margin, h(c) = max(0, (d_safe - c) / d_safe)^2 with d_safe =
// safe_frac * spacing, h_sep likewise with d_sep = separation_frac * spacing,
// g the own goal slot, R = v_cruise * T the cruise reach of the horizon,
// d* = max(0, |p_0 - g| - R) the distance left after flying at cruise speed
// (so the plan is pulled to cruise speed, not to max speed: the headroom lets a
// UAV catch up with its formation) and ph(e) = sqrt(e^2 + 0.05^2) - 0.05
// (pseudo-Huber: linear pull, smooth at 0). The spacing is the smallest
// distance between two formation offsets.
//
// The gradient is analytic; the solver (NLopt, default LD_LBFGS) starts from
// the best of a few seed plans (the previous plan shifted by one decision,
// constant-velocity plans fanned about the goal direction for the multi-rotor,
// constant-turn-rate plans for the fixed-wing), which also breaks the left/right
// symmetry in front of an obstacle. The solver stops after max_evals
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
  double w_formation = 2.0;   // formation similarity
  double w_obstacle = 30.0;   // obstacles and ground
  double w_separation = 30.0; // neighbours
  double w_smooth = 0.2;      // change of velocity
  double w_progress = 1.0;    // distance to the goal slot
  double w_speed = 20.0;      // multi-rotor speed over max
  // --- Shapes ---
  double sigma = 1.0;            // Laplacian edge-weight width, relative to the mean distance
  double safe_frac = 0.25;       // d_safe = frac * spacing beyond the threat margin
  double separation_frac = 0.35; // d_sep = frac * spacing between bodies
  double cruise_frac = 0.85;     // v_cruise = frac * max speed
  double min_altitude_m = 2.0;   // ground clearance below which the ground term grows [m]
  double yaw_gain = 1.0;         // multi-rotor: yaw rate toward the velocity [1/s]
  // --- Solver ---
  std::string algorithm = "LD_LBFGS";  // NLopt local algorithm (LD_* use the gradient)
  int max_evals = 40;                  // objective evaluations per optimization
  double max_time_ms = 0.0;            // wall-clock cap per optimization; 0: none
                                       //   (a time cap makes rollouts machine-dependent)
  double xtol_rel = 1e-4;              // relative step tolerance
  int seed_plans = 7;                  // seed plans tried before the solver (1: warm start only)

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
  // Solver runs that ended with an NLopt failure (the best plan seen is used).
  int64_t solver_failures() const { return solver_failures_; }
  int64_t evaluations() const { return evaluations_; }

  struct Problem;

 private:
  void prepare(const sim::LocalView& v);
  double cost(const double* x, double* grad);
  static double nlopt_objective(unsigned n, const double* x, double* grad, void* data);
  void seed_plan(int which, std::vector<double>& x) const;
  void shift_plan(std::vector<double>& x, double dt) const;
  void command(const sim::LocalView& v, const std::vector<double>& x, std::span<float> action) const;

  struct Memory {
    std::vector<double> plan;  // last plan (plan_size())
    bool has_plan = false;
    int since_replan = 0;      // decisions since the last optimization
  };

  PicoParams p_;
  int algorithm_ = 0;  // nlopt::algorithm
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
