// Rewards at the predicted next state (DESIGN.md section 5: the prediction
// network's output feeds the reward calculation). After decision t the
// world is at s_{t+1}; the UAV's frame of t+1 is built, and the predictor
// says where every node of it will be H decisions later. The state-dependent
// ("dense") terms of sim/reward.hpp — speed, angular, obstacle, formation,
// progress — are evaluated at that predicted state, so the reward of an
// action anticipates where it leads; the event terms (goal, crash, time)
// stay those of the decision itself.
//
// Predicted state of UAV u (world frame; d, dv the node's predicted
// normalized displacement and velocity change, R the formation -> world rotation):
//   p = p_u(t+1) + R d position_m,   v = v_u(t+1) + R dv speed_mps
//   other UAVs present: p_j + R d_j position_m for the neighbours heard in
//     the frame (node j present), p_j(t+1) for the others
//   slot: the true slot plus the mean predicted displacement of the present
//     UAV nodes (the formation moves with the swarm)
//   nearest obstacle: the nearest of the sensed ones to the predicted p
//   progress: (dist(t) - dist_pred) over the 1 + H decisions it spans
//   omega: as at t+1
// Truth plus predicted motion: rewards are a training signal (like the
// world's own, which is judged on the truth); only the motion comes from
// the predictor.
//
// Modes (TrainConfig::predictor_reward): actual (the world's reward),
// predicted (dense terms at the predicted state), blend:
//   r = r_actual + beta (dense_predicted - dense_actual),  beta = 1 for predicted.
#pragma once

#include <span>
#include <string>

#include "rl/predict/graph.hpp"
#include "sim/world.hpp"

namespace coadm::rl::predict {

enum class RewardMode { kActual, kPredicted, kBlend };
RewardMode reward_mode_from_string(const std::string& s);  // throws UserError
const char* to_string(RewardMode m);
// beta of a mode: 0 for actual, 1 for predicted, `blend` for blend.
double reward_blend_weight(RewardMode m, double blend);

// Sum of the dense terms (speed, angular, obstacle, formation, progress) of
// UAV uav's reward for the decision just taken in w, at the predicted state.
// frame: the UAV's frame of the state after the decision; prediction: the
// predictor's N x kTargetSize output for it; prev_goal_dist_m: the UAV's
// distance to its final goal slot before the decision. terms, when given
// (kNumRewardTerms floats), receives the predicted weighted terms (event terms 0).
double predicted_dense_reward(const sim::World& w, int uav, const GraphFrame& frame,
                              std::span<const float> prediction, const GraphScale& scale,
                              double prev_goal_dist_m, int horizon, std::span<float> terms = {});

// The same sum of the world's own terms for the decision (state().reward_terms).
double actual_dense_reward(const sim::World& w, int uav);

}  // namespace coadm::rl::predict
