#include "sim/reward.hpp"

#include <gtest/gtest.h>

#include <array>
#include <limits>
#include <vector>

#include "sim/config.hpp"

namespace coadm::sim {

TEST(Reward, SpeedTermPeaksAtDesiredSpeed) {
  EXPECT_DOUBLE_EQ(speed_reward(3.0, 3.0, 3.3), 1.0);
  EXPECT_LT(speed_reward(1.0, 3.0, 3.3), speed_reward(2.5, 3.0, 3.3));
  EXPECT_NEAR(speed_reward(0.0, 3.3, 3.3), std::exp(-1.0), 1e-12);
}

TEST(Reward, AngularTermPenalizesRate) {
  EXPECT_DOUBLE_EQ(angular_reward(0, 0), 1.0);
  EXPECT_DOUBLE_EQ(angular_reward(180, 0), 0.5);
  EXPECT_DOUBLE_EQ(angular_reward(720, 0), 0.0);
}

TEST(Reward, PotentialFieldAndObstacleTerm) {
  const Eigen::Vector3d p(0, 0, 0), goal(10, 0, 0);
  const Eigen::Vector3d fa = attraction_force(p, goal, 1.0);
  EXPECT_NEAR(fa.norm(), 1.0, 1e-12);  // bounded
  EXPECT_EQ(repulsion_force(5.0, Eigen::Vector3d::UnitY(), 1.0, 4.0, 1.0), Eigen::Vector3d::Zero());
  const Eigen::Vector3d fr = repulsion_force(1.0, Eigen::Vector3d::UnitY(), 1.0, 4.0, 1.0);
  EXPECT_NEAR(fr.y(), (1.0 - 0.25), 1e-12);
  // Flying along the force, clear of obstacles: +1; against it: -1.
  EXPECT_DOUBLE_EQ(obstacle_reward(Eigen::Vector3d(2, 0, 0), fa, 10.0, 1.0), 1.0);
  EXPECT_DOUBLE_EQ(obstacle_reward(Eigen::Vector3d(-2, 0, 0), fa, 10.0, 1.0), -1.0);
  // Inside the safe distance c0 the term drops linearly.
  EXPECT_DOUBLE_EQ(obstacle_reward(Eigen::Vector3d(2, 0, 0), fa, 0.5, 1.0), 0.5);
}

// One UAV's terms assembled from its inputs; the clearance is the nearest of
// obstacle (distance - body radius) and UAV (distance - 2 body radii).
TEST(Reward, TermsOfOneUavAndItsClearance) {
  const WorldConfig c = default_world_config(AirframeType::kMultirotor, ScenarioType::kOpen);
  const RewardConfig& rc = c.reward;
  const double vmax = c.airframe.max_speed(), body = c.airframe.body_radius();
  RewardInput in;
  in.pos = {0, 0, 10};
  in.goal = {10, 0, 10};
  in.vel = {rc.optimal_speed_frac * vmax, 0, 0};  // at the optimal speed, toward the goal
  in.slot = in.pos + Eigen::Vector3d(c.formation.spacing_m, 0, 0);  // one spacing off
  in.prev_goal_dist_m = 10.5;
  in.goal_dist_m = 10.0;
  in.nearest.obstacle = 0;
  in.nearest.distance = 5.0;
  in.nearest.closest = {0, -5, 10};
  const std::vector<Eigen::Vector3d> others = {Eigen::Vector3d(0, 2, 10)};
  in.others = others;
  in.crashed = true;
  std::array<float, kNumRewardTerms> t{};
  const double clearance = reward_terms(in, c, t);
  EXPECT_DOUBLE_EQ(clearance, 2.0 - 2 * body);
  EXPECT_FLOAT_EQ(t[kRSpeed], static_cast<float>(rc.w_speed));
  EXPECT_FLOAT_EQ(t[kRAngular], static_cast<float>(rc.w_angular));
  EXPECT_FLOAT_EQ(t[kRFormation], static_cast<float>(-rc.w_formation));
  EXPECT_FLOAT_EQ(t[kRProgress],
                  static_cast<float>(rc.w_progress * 0.5 / (vmax * c.episode.decision_dt_s)));
  EXPECT_FLOAT_EQ(t[kRCrash], static_cast<float>(-rc.crash_penalty));
  EXPECT_EQ(t[kRGoal], 0.0f);
  EXPECT_FLOAT_EQ(t[kRTime], static_cast<float>(-rc.time_penalty));
  {
    // Progress capped at half the top speed: 0.5 m in a decision counts as
    // 0.5 vmax dt; a slower decision's progress counts in full.
    WorldConfig capped = c;
    capped.reward.progress_speed_frac = 0.5;
    std::array<float, kNumRewardTerms> tc{};
    reward_terms(in, capped, tc);
    EXPECT_FLOAT_EQ(tc[kRProgress], static_cast<float>(rc.w_progress * 0.5));
    RewardInput slow = in;
    slow.goal_dist_m = 10.4;
    reward_terms(slow, capped, tc);
    EXPECT_FLOAT_EQ(tc[kRProgress], static_cast<float>(rc.w_progress * 0.1 / (vmax * c.episode.decision_dt_s)));
  }
  {
    // The speed term on the velocity: at v* straight at the goal it scores
    // as on speeds; at the same speed at right angles to the goal line
    // |v - v*| = sqrt(2) v*, where the speed-only term still scores 1.
    WorldConfig vel = c;
    vel.reward.speed_velocity = true;
    std::array<float, kNumRewardTerms> tv{};
    reward_terms(in, vel, tv);
    EXPECT_FLOAT_EQ(tv[kRSpeed], static_cast<float>(rc.w_speed));
    RewardInput side = in;
    side.vel = {0, rc.optimal_speed_frac * vmax, 0};
    reward_terms(side, vel, tv);
    EXPECT_FLOAT_EQ(tv[kRSpeed], static_cast<float>(rc.w_speed * std::exp(-std::sqrt(2.0))));
    reward_terms(side, c, tv);
    EXPECT_FLOAT_EQ(tv[kRSpeed], static_cast<float>(rc.w_speed));
    // At the goal slot v* is 0: any motion scores less than hovering.
    RewardInput there = side;
    there.goal = there.pos;
    reward_terms(there, vel, tv);
    EXPECT_FLOAT_EQ(tv[kRSpeed], static_cast<float>(rc.w_speed * std::exp(-1.0)));
  }
  // The neighbour (1.6 m off, inside d0) bends the force away from the flight direction.
  EXPECT_LT(t[kRObstacle], static_cast<float>(rc.w_obstacle));
  float sum = 0;
  for (float x : t) sum += x;
  EXPECT_FLOAT_EQ(reward_total(t), sum);
  // Nothing around: infinite clearance, the goal bonus on arrival.
  in.nearest = geom::Nearest{};
  in.others = {};
  in.crashed = false;
  in.arrived = true;
  EXPECT_EQ(reward_terms(in, c, t), std::numeric_limits<double>::infinity());
  EXPECT_FLOAT_EQ(t[kRGoal], static_cast<float>(rc.goal_bonus));
  EXPECT_EQ(t[kRCrash], 0.0f);
  EXPECT_FLOAT_EQ(t[kRObstacle], static_cast<float>(rc.w_obstacle));  // along the force, clear
}

// Swarm-level team terms (the team reward's surplus over the UAVs' own):
// a swarm in its reference shape loses nothing to the formation term, a
// stretched one does (VSSIM's quantity, invariant to where the swarm is), two
// UAVs inside the safe distance cost their share, crashed UAVs leave the
// formation term, and the arrival bonus comes only with the swarm's arrival.
TEST(Reward, TeamTermsOfTheSwarm) {
  WorldConfig cfg;  // multi-rotor defaults: c0 = 1 m
  cfg.reward.w_team_formation = 2.0;
  cfg.reward.w_team_conflict = 0.5;
  cfg.reward.team_arrival_bonus = 7.0;
  cfg.reward.team_crash_penalty = 30.0;
  const double body = cfg.airframe.body_radius();
  const std::vector<Eigen::Vector3d> offsets = {{0, 0, 0}, {3, 0, 0}, {0, 3, 0}, {-3, 0, 0}};
  std::vector<Eigen::Vector3d> pos;
  for (const auto& d : offsets) pos.push_back(d + Eigen::Vector3d(40, -2, 10));
  std::vector<uint8_t> present(4, 1), crashed(4, 0);
  std::vector<double> sx(6), sy(6);
  std::array<float, kNumTeamTerms> t{};
  TeamRewardInput in{pos, offsets, present, crashed, false};
  EXPECT_NEAR(team_reward_terms(in, cfg, t, sx, sy), 0.0, 1e-6);
  EXPECT_NEAR(t[kTFormation], 0.0, 1e-6);
  EXPECT_EQ(t[kTConflict], 0.0f);
  EXPECT_EQ(t[kTArrival], 0.0f);
  EXPECT_EQ(t[kTLoss], 0.0f);
  // Stretched along x: the pairwise distances no longer match the reference.
  std::vector<Eigen::Vector3d> stretched = pos;
  for (auto& p : stretched) p.x() = 40 + 2.0 * (p.x() - 40);
  in.pos = stretched;
  team_reward_terms(in, cfg, t, sx, sy);
  std::vector<double> x, y;
  for (size_t i = 0; i < 4; ++i) {
    for (size_t j = i + 1; j < 4; ++j) {
      x.push_back((stretched[i] - stretched[j]).norm());
      y.push_back((offsets[i] - offsets[j]).norm());
    }
  }
  const double ssim = distance_ssim(x, y);
  EXPECT_LT(ssim, 0.99);
  EXPECT_NEAR(t[kTFormation], -2.0 * (1.0 - ssim), 1e-6);
  // UAV 1 moved to a 0.4 m gap from UAV 0: conflict (c0 - 0.4) / c0 = 0.6, weight 0.5.
  std::vector<Eigen::Vector3d> close = pos;
  close[1] = close[0] + Eigen::Vector3d(0.4 + 2 * body, 0, 0);
  in.pos = close;
  team_reward_terms(in, cfg, t, sx, sy);
  EXPECT_NEAR(t[kTConflict], -0.5 * 0.6, 1e-6);
  // A crashed UAV leaves the formation term (the other three keep their shape)
  // but still conflicts in the decision it crashed, and costs the swarm its
  // success once: two crashes in one decision cost twice.
  crashed[1] = 1;
  EXPECT_NEAR(team_reward_terms(in, cfg, t, sx, sy), -0.5 * 0.6 - 30.0, 1e-5);
  EXPECT_NEAR(t[kTFormation], 0.0, 1e-6);
  EXPECT_NEAR(t[kTConflict], -0.5 * 0.6, 1e-6);
  EXPECT_EQ(t[kTLoss], -30.0f);
  crashed[3] = 1;
  team_reward_terms(in, cfg, t, sx, sy);
  EXPECT_EQ(t[kTLoss], -60.0f);
  crashed[3] = 0;
  // Absent UAVs take no part at all; fewer than 3 in formation: no formation term.
  present[1] = 0;
  present[2] = 0;
  team_reward_terms(in, cfg, t, sx, sy);
  EXPECT_EQ(t[kTConflict], 0.0f);
  EXPECT_EQ(t[kTFormation], 0.0f);
  EXPECT_EQ(t[kTLoss], 0.0f);  // UAV 1 crashed in an earlier decision: no second loss
  in.swarm_arrived = true;
  EXPECT_NEAR(team_reward_terms(in, cfg, t, sx, sy), 7.0, 1e-6);
  EXPECT_EQ(t[kTArrival], 7.0f);
}

}  // namespace coadm::sim
