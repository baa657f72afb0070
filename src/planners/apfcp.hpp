// APFCP: improved artificial potential field plus consensus formation
// control (the paper's baseline [11,12]), decentralized: each UAV uses its own
// view (sensed obstacles, neighbours over the communication graph, the
// mission's formation offsets).
//
// Acceleration of UAV i (DESIGN.md section 3):
//   u_i = F_rep + F_tan - k_f sum_j a_ij ((p_i - p_j) - (d_i - d_j)) - k_v (v_i - v_ref)
//   v_ref = F_att = v_cruise (g_i - p_i) / max(|g_i - p_i|, d_sat)   bounded attraction
//   F_rep = sum_k (k_rep v_cruise / T) e(rho_k) s(rho_g) n_k,   rho_k < rho0,
//           e(rho) = (exp(-rho / sigma) - exp(-rho0 / sigma)) / (1 - exp(-rho0 / sigma))
//           exponential in the clearance rho_k (smooth, bounded, 1 at contact:
//           no oscillation from a 1/rho^2 blow-up), n_k away from obstacle k,
//           scaled by the goal distance s(rho_g) = min(1, rho_g / rho0) so the
//           goal stays the global minimum (improved APF)
//   F_tan = the same magnitude turned 90 deg toward the goal side, for
//           obstacles ahead (escapes the head-on local minimum)
//   a_ij = 1 for neighbours in communication range
// The velocity command integrates u over the horizon T: v_cmd = v_i + T u_i,
// clamped to max speed (k_v = 1/T makes it v_ref + T (F_rep + consensus)).
// The fixed-wing, which cannot brake, measures obstacle clearances from its
// predicted position p + v t_la (t_la = fixedwing_lookahead_s) as well.
// Neighbours whose predicted closest approach within T is nearer than the
// separation distance add a repulsion too.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "planners/common.hpp"

namespace coadm::planners {

struct ApfcpParams {
  double cruise_speed_frac = 0.8;   // v_cruise / max speed
  double saturation_m = 2.0;        // d_sat: attraction is full beyond this [m]
  double repulsion_gain = 1.5;      // k_rep: repulsion at contact / cruise speed
  double influence_frac = 0.5;      // rho0 = this * sensing range
  double sigma_frac = 0.4;          // sigma = this * rho0
  double tangent_gain = 1.5;        // F_tan / F_rep for obstacles ahead
  double consensus_gain = 0.4;      // k_f [1/s^2]
  double horizon_s = 1.0;           // T [s]; k_v = 1/T
  double separation_frac = 0.6;     // neighbour repulsion inside this * formation spacing
  double separation_gain = 2.0;     // [m/s^2]
  double yaw_gain = 1.0;            // multi-rotor yaw toward velocity [1/s]
  double fixedwing_lookahead_s = 1.0;  // fixed-wing: obstacles seen from p + v t [s]
  void read(YamlMap& m);
};

class ApfcpPolicy : public sim::Policy {
 public:
  explicit ApfcpPolicy(ApfcpParams p = {}) : p_(p) {}
  std::string name() const override { return "apfcp"; }
  void act(const sim::Observation& obs, std::span<float> recurrent, std::span<float> action) override;
  // The acceleration u_i of the header formula (for tests).
  Vector3d acceleration(const sim::LocalView& v);
  const ApfcpParams& params() const { return p_; }

 private:
  ApfcpParams p_;
  std::vector<ObstaclePoint> obstacles_;  // scratch
};

std::unique_ptr<sim::Policy> make_apfcp(const std::string& params_file);

}  // namespace coadm::planners
