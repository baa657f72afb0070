// Per-UAV reward terms. The paper's Eq. 6 (garbled by extraction) is read as:
//
//   R_v = exp(-| |v| - |v*| | / v_opt)                   speed term, in (0, 1]
//   R_w = 1 - min(1, | |w| - |w*| | / 360 deg/s)         angular term, in [0, 1]
//   R_o = (v / |v|) . F / |F| - max(0, (c0 - d) / c0)    collision-distance term
//         with F = F_gra + F_rep the artificial potential field force,
//         d the clearance to the nearest obstacle or UAV, c0 the safe distance
//   R_n = w_v R_v + w_w R_w + w_o R_o  (Eq. 6)
//
// where v* is the desired velocity (toward the goal slot at the optimal speed
// v_opt, slowing within 2 s of the goal) and w* = 0 (straight flight). The
// potential field (Section 3.3, improved APF so the goal stays the global
// minimum):
//   F_gra = eta (p_goal - p) / max(1, |p_goal - p|)        bounded attraction
//   F_rep = sum_k beta (1/d_k - 1/d0) (1/d_k^2) n_k (|p - p_goal| / L)^rho
//           over obstacles and UAVs with clearance d_k < d0, n_k pointing away.
// The project adds (weights in RewardConfig):
//   formation  -min(|e_i| / spacing, 2), e_i the error to the formation slot
//   progress   (dist_prev - dist_now) / (v_max decision_dt), toward the goal slot
//   goal       +goal_bonus once on arrival; crash -crash_penalty once
//   time       -time_penalty per decision while flying
#pragma once

#include <Eigen/Core>

namespace coadm::sim {

double speed_reward(double speed, double desired_speed, double optimal_speed);
double angular_reward(double rate_dps, double desired_rate_dps);
Eigen::Vector3d attraction_force(const Eigen::Vector3d& pos, const Eigen::Vector3d& goal,
                                 double eta);
// Repulsion from one obstacle point at clearance d along unit normal n (away
// from the obstacle); zero beyond d0. goal_factor = (|p - p_goal| / L)^rho.
Eigen::Vector3d repulsion_force(double clearance, const Eigen::Vector3d& away, double beta,
                                double d0, double goal_factor);
double obstacle_reward(const Eigen::Vector3d& vel, const Eigen::Vector3d& force, double clearance,
                       double safe_distance);

}  // namespace coadm::sim
