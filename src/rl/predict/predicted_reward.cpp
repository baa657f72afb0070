#include "rl/predict/predicted_reward.hpp"

#include <algorithm>
#include <array>
#include <vector>

#include "core/error.hpp"
#include "sim/reward.hpp"
#include "sim/reward_input.hpp"

namespace coadm::rl::predict {

namespace {
using Eigen::Vector3d;
constexpr std::array<int, 5> kDense = {sim::kRSpeed, sim::kRAngular, sim::kRObstacle,
                                       sim::kRFormation, sim::kRProgress};
}  // namespace

RewardMode reward_mode_from_string(const std::string& s) {
  if (s == "actual") return RewardMode::kActual;
  if (s == "predicted") return RewardMode::kPredicted;
  if (s == "blend") return RewardMode::kBlend;
  throw UserError("unknown predictor reward '" + s + "' (expected predicted, actual or blend)");
}

const char* to_string(RewardMode m) {
  switch (m) {
    case RewardMode::kActual: return "actual";
    case RewardMode::kPredicted: return "predicted";
    case RewardMode::kBlend: return "blend";
  }
  return "?";
}

double reward_blend_weight(RewardMode m, double blend) {
  switch (m) {
    case RewardMode::kActual: return 0.0;
    case RewardMode::kPredicted: return 1.0;
    case RewardMode::kBlend: return blend;
  }
  return 0.0;
}

double actual_dense_reward(const sim::World& w, int uav) {
  const float* t = w.state().reward_terms.data() + static_cast<size_t>(uav) * sim::kNumRewardTerms;
  double sum = 0;
  for (int k : kDense) sum += t[k];
  return sum;
}

double predicted_dense_reward(const sim::World& w, int uav, const GraphFrame& frame,
                              std::span<const float> prediction, const GraphScale& scale,
                              double prev_goal_dist_m, int horizon, std::span<float> terms) {
  const int n = w.n_uav();
  const size_t nodes = frame.mask.size();
  COADM_CHECK(prediction.size() == nodes * kTargetSize && uav >= 0 && uav < n &&
                  static_cast<size_t>(n) <= nodes && frame.mask[static_cast<size_t>(uav)] > 0.0f,
              "predicted_dense_reward: frame, prediction and UAV do not fit");
  const sim::LocalView& view = w.observation(uav).view;
  const double h = view.formation_heading;
  auto displacement = [&](int q) -> Vector3d {
    const float* y = prediction.data() + static_cast<size_t>(q) * kTargetSize;
    return formation_to_world(Vector3d(y[0], y[1], y[2]), h) * scale.position_m;
  };
  auto velocity_change = [&](int q) -> Vector3d {
    const float* y = prediction.data() + static_cast<size_t>(q) * kTargetSize;
    return formation_to_world(Vector3d(y[3], y[4], y[5]), h) * scale.speed_mps;
  };

  // The predicted motion: every UAV heard this decision moves by its
  // predicted displacement (the others stay), the slot with their mean.
  thread_local std::vector<Vector3d> moved, others;  // scratch: no allocation once grown
  moved.assign(static_cast<size_t>(n), Vector3d::Zero());
  Vector3d mean_disp = Vector3d::Zero();
  int heard = 0;
  for (int j = 0; j < n; ++j) {
    if (frame.mask[static_cast<size_t>(j)] <= 0.0f) continue;
    moved[static_cast<size_t>(j)] = displacement(j);
    mean_disp += moved[static_cast<size_t>(j)];
    ++heard;
  }
  sim::SwarmMotion motion;
  motion.displacement = moved;
  motion.velocity_change = velocity_change(uav);
  motion.slot_shift = mean_disp / std::max(1, heard);
  const sim::RewardInput in = sim::reward_input(w, uav, prev_goal_dist_m, others, motion);
  std::array<float, sim::kNumRewardTerms> t{};
  sim::reward_terms(in, w.config(), t);
  t[sim::kRProgress] /= static_cast<float>(1 + horizon);  // the distance covers 1 + H decisions
  t[sim::kRGoal] = t[sim::kRCrash] = t[sim::kRTime] = 0.0f;
  if (!terms.empty()) {
    COADM_CHECK(terms.size() == t.size(), "predicted_dense_reward: terms size");
    std::copy(t.begin(), t.end(), terms.begin());
  }
  double sum = 0;
  for (int k : kDense) sum += t[static_cast<size_t>(k)];
  return sum;
}

}  // namespace coadm::rl::predict
