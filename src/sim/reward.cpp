#include "sim/reward.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "core/error.hpp"

namespace coadm::sim {

using Eigen::Vector3d;

const char* reward_term_name(int t) {
  static const char* names[kNumRewardTerms] = {"speed", "angular", "obstacle", "formation",
                                               "progress", "goal", "crash", "time"};
  return t >= 0 && t < kNumRewardTerms ? names[t] : "?";
}

double speed_reward(double speed, double desired_speed, double optimal_speed) {
  return std::exp(-std::abs(speed - desired_speed) / optimal_speed);
}

double angular_reward(double rate_dps, double desired_rate_dps) {
  return 1.0 - std::min(1.0, std::abs(rate_dps - desired_rate_dps) / 360.0);
}

Eigen::Vector3d attraction_force(const Eigen::Vector3d& pos, const Eigen::Vector3d& goal,
                                 double eta) {
  const Eigen::Vector3d d = goal - pos;
  return eta * d / std::max(1.0, d.norm());
}

Eigen::Vector3d repulsion_force(double clearance, const Eigen::Vector3d& away, double beta,
                                double d0, double goal_factor) {
  if (clearance >= d0) return Eigen::Vector3d::Zero();
  const double d = std::max(clearance, 0.05);
  return beta * (1.0 / d - 1.0 / d0) / (d * d) * goal_factor * away;
}

double obstacle_reward(const Eigen::Vector3d& vel, const Eigen::Vector3d& force, double clearance,
                       double safe_distance) {
  const double vn = vel.norm(), fn = force.norm();
  const double align = (vn > 1e-6 && fn > 1e-9) ? vel.dot(force) / (vn * fn) : 0.0;
  return align - std::max(0.0, (safe_distance - clearance) / safe_distance);
}

double reward_terms(const RewardInput& in, const WorldConfig& cfg, std::span<float> terms) {
  COADM_ASSERT(terms.size() == static_cast<size_t>(kNumRewardTerms));
  const RewardConfig& rc = cfg.reward;
  const double vmax = cfg.airframe.max_speed();
  const double v_opt = rc.optimal_speed_frac * vmax;
  const double body = cfg.airframe.body_radius();
  const double dt = cfg.episode.decision_dt_s;
  const double len = std::max(1.0, cfg.scenario.length_m);
  float* t = terms.data();
  std::fill(t, t + kNumRewardTerms, 0.0f);
  const Vector3d to_goal = in.goal - in.pos;
  // Desired speed: v_opt, slowing within 2 s of the goal slot.
  const double v_des = std::min(v_opt, 0.5 * to_goal.norm());
  const double speed = in.vel.norm();
  // Potential field force and clearance to obstacles and neighbours.
  Vector3d force = attraction_force(in.pos, in.goal, rc.attraction_gain);
  const double goal_factor = std::pow(to_goal.norm() / len, rc.goal_exponent);
  double clearance = std::numeric_limits<double>::infinity();
  const geom::Nearest& nr = in.nearest;
  if (nr.obstacle >= 0) {
    const double c = nr.distance - body;
    Vector3d away = in.pos - nr.closest;
    away = away.norm() > 1e-9 ? Vector3d(away.normalized()) : Vector3d::UnitZ();
    force += repulsion_force(c, away, rc.repulsion_gain, rc.influence_distance_m, goal_factor);
    clearance = std::min(clearance, c);
  }
  for (const Vector3d& pj : in.others) {
    const Vector3d d = in.pos - pj;
    const double c = d.norm() - 2 * body;
    if (c < rc.influence_distance_m) {
      force += repulsion_force(c, d.normalized(), rc.repulsion_gain, rc.influence_distance_m,
                               goal_factor);
    }
    clearance = std::min(clearance, c);
  }
  const double rate_dps = in.omega.norm() * 180.0 / M_PI;
  // The speed term on speeds (any heading at v* scores 1) or on the velocity
  // (only v* straight at the goal slot does).
  const double dist = to_goal.norm();
  const double r_speed =
      rc.speed_velocity
          ? std::exp(-(in.vel - (dist > 1e-9 ? Vector3d(to_goal * (v_des / dist)) : Vector3d::Zero())).norm() / v_opt)
          : speed_reward(speed, v_des, v_opt);
  t[kRSpeed] = static_cast<float>(rc.w_speed * r_speed);
  t[kRAngular] = static_cast<float>(rc.w_angular * angular_reward(rate_dps, 0.0));
  t[kRObstacle] = static_cast<float>(rc.w_obstacle *
                                     obstacle_reward(in.vel, force, clearance, rc.safe_distance_m));
  const double ferr = (in.pos - in.slot).norm() / cfg.formation.spacing_m;
  t[kRFormation] = static_cast<float>(-rc.w_formation * std::min(ferr, 2.0));
  // Progress counts up to progress_speed_frac of the top speed: beyond it a
  // faster flight earns no more (1: every metre counts, uncapped).
  double progress = in.prev_goal_dist_m - in.goal_dist_m;
  if (rc.progress_speed_frac < 1.0) progress = std::min(progress, rc.progress_speed_frac * vmax * dt);
  t[kRProgress] = static_cast<float>(rc.w_progress * progress / (vmax * dt));
  t[kRTime] = static_cast<float>(-rc.time_penalty);
  if (in.arrived) t[kRGoal] = static_cast<float>(rc.goal_bonus);
  if (in.crashed) t[kRCrash] = static_cast<float>(-rc.crash_penalty);
  return clearance;
}

float reward_total(std::span<const float> terms) {
  float r = 0;
  for (float x : terms) r += x;
  return r;
}

double team_reward_terms(const TeamRewardInput& in, const WorldConfig& cfg, std::span<float> terms,
                         std::span<double> scratch_x, std::span<double> scratch_y) {
  COADM_ASSERT(terms.size() == static_cast<size_t>(kNumTeamTerms));
  const RewardConfig& rc = cfg.reward;
  const size_t n = in.pos.size();
  COADM_ASSERT(in.offsets.size() == n && in.present.size() == n && in.crashed.size() == n);
  COADM_ASSERT(scratch_x.size() >= n * (n - 1) / 2 && scratch_y.size() >= n * (n - 1) / 2);
  std::fill(terms.begin(), terms.end(), 0.0f);
  const double c0 = rc.safe_distance_m, body = cfg.airframe.body_radius();
  size_t k = 0, members = 0;
  double conflict = 0;
  int lost = 0;
  for (size_t i = 0; i < n; ++i) {
    if (!in.present[i]) continue;
    members += in.crashed[i] ? 0 : 1;
    lost += in.crashed[i] ? 1 : 0;  // present and crashed: crashed during this decision
    for (size_t j = i + 1; j < n; ++j) {
      if (!in.present[j]) continue;
      const double d = (in.pos[i] - in.pos[j]).norm();
      conflict += std::clamp((c0 - (d - 2 * body)) / c0, 0.0, 1.0);
      if (in.crashed[i] || in.crashed[j]) continue;
      scratch_x[k] = d;
      scratch_y[k] = (in.offsets[i] - in.offsets[j]).norm();
      ++k;
    }
  }
  if (members >= 3) {
    const double s = distance_ssim(scratch_x.first(k), scratch_y.first(k));
    terms[kTFormation] = static_cast<float>(-rc.w_team_formation * std::max(0.0, 1.0 - s));  // s <= 1 up to rounding
  }
  terms[kTConflict] = static_cast<float>(-rc.w_team_conflict * conflict);
  if (in.swarm_arrived) terms[kTArrival] = static_cast<float>(rc.team_arrival_bonus);
  terms[kTLoss] = static_cast<float>(-rc.team_crash_penalty * lost);
  double total = 0;
  for (float t : terms) total += t;
  return total;
}

}  // namespace coadm::sim
