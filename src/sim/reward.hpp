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
//
// reward_terms() assembles them for one UAV at one decision (World calls it
// for every UAV flying during the decision; the others get zeros).
#pragma once

#include <Eigen/Core>
#include <span>

#include "geometry/geometry.hpp"
#include "sim/config.hpp"
#include "sim/formation.hpp"

namespace coadm::sim {

// Reward components of one decision, in WorldState::reward_terms order.
enum RewardTerm { kRSpeed = 0, kRAngular, kRObstacle, kRFormation, kRProgress, kRGoal, kRCrash,
                  kRTime, kNumRewardTerms };
const char* reward_term_name(int term);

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

// What one UAV's reward at one decision is computed from: its true state after
// the decision, world frame, SI units.
struct RewardInput {
  Eigen::Vector3d pos = Eigen::Vector3d::Zero();    // [m]
  Eigen::Vector3d vel = Eigen::Vector3d::Zero();    // [m/s]
  Eigen::Vector3d omega = Eigen::Vector3d::Zero();  // body rates [rad/s]
  Eigen::Vector3d goal = Eigen::Vector3d::Zero();   // own goal slot at its current target [m]
  Eigen::Vector3d slot = Eigen::Vector3d::Zero();   // slot the formation error is measured to [m]
  double prev_goal_dist_m = 0.0;  // distance to the final goal slot at the last decision [m]
  double goal_dist_m = 0.0;       // ... and now [m]
  geom::Nearest nearest;          // nearest sensed obstacle (obstacle < 0: none)
  std::span<const Eigen::Vector3d> others;  // positions of the other UAVs present, id order [m]
  bool arrived = false;                     // reached its goal during this decision
  bool crashed = false;                     // crashed during this decision
};

// Writes the weighted terms (kNumRewardTerms floats, RewardTerm order) of one
// UAV flying during the decision and returns its clearance d [m] to the
// nearest sensed obstacle or UAV present (infinity when none):
//   v* = min(v_opt, |goal - p| / 2), v_opt = optimal_speed_frac * v_max
//   speed     w_speed R_v(|v|, v*, v_opt); with speed_term: velocity,
//             w_speed exp(-|v - v* g| / v_opt), g the unit vector to the goal
//             slot, so a flight at an angle to its goal scores less
//   angular   w_angular R_w(|w| in deg/s, 0)
//   obstacle  w_obstacle R_o(v, F_gra(goal) + sum F_rep, d, c0), the repulsions
//             from the nearest obstacle (clearance = distance - body radius)
//             and from every other UAV (clearance |p - p_j| - 2 body radius)
//   formation -w_formation min(|p - slot| / spacing, 2)
//   progress  w_progress (prev_goal_dist - goal_dist) / (v_max decision_dt)
//   goal      goal_bonus if arrived;  crash  -crash_penalty if crashed
//   time      -time_penalty
double reward_terms(const RewardInput& in, const WorldConfig& cfg, std::span<float> terms);

// Sum of the terms, in RewardTerm order (the reward of Eq. 6 plus extras).
float reward_total(std::span<const float> terms);

// Swarm-level terms of one decision, in WorldState::team_terms order: the
// part of the team reward r_tot that no UAV's own reward holds (Section 3.5:
// the credit allocation splits it among the UAVs by their critics).
enum TeamTerm { kTFormation = 0, kTConflict, kTArrival, kTLoss, kNumTeamTerms };

// What the swarm-level terms are computed from: the swarm after the decision,
// world frame, SI units.
struct TeamRewardInput {
  std::span<const Eigen::Vector3d> pos;      // (n) positions [m]
  std::span<const Eigen::Vector3d> offsets;  // (n) formation offsets d_i [m]
  std::span<const uint8_t> present;          // (n) 1: the UAV takes part (flying, holding at
                                             //     its goal, or finished during this decision)
  std::span<const uint8_t> crashed;          // (n) 1: crashed (never in the formation term)
  bool swarm_arrived = false;                // every UAV reached its goal by this decision
};

// Writes the weighted team terms (kNumTeamTerms floats) and returns their sum:
//   formation  -w_team_formation (1 - SSIM(x, y)), x the pairwise distances of
//              the UAVs present and not crashed, y the reference distances
//              |d_i - d_j| of the same pairs (VSSIM's quantity, Eq. 18); 0 with
//              fewer than 3 such UAVs
//   conflict   -w_team_conflict sum over present pairs i < j of
//              min(1, max(0, (c0 - g_ij) / c0)), g_ij = |p_i - p_j| - 2 body radius
//   arrival    team_arrival_bonus if swarm_arrived
//   loss       -team_crash_penalty per UAV that crashed during this decision
//              (present and crashed): the swarm's success is lost with it
// scratch_x, scratch_y hold at least n(n-1)/2 doubles (nothing is allocated).
double team_reward_terms(const TeamRewardInput& in, const WorldConfig& cfg, std::span<float> terms,
                         std::span<double> scratch_x, std::span<double> scratch_y);

}  // namespace coadm::sim
