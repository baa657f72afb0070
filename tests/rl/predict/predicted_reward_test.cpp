// Rewards at the predicted next state: with no predicted motion they are the
// world's own dense terms (progress spread over the 1 + H decisions), and a
// predicted approach to an obstacle costs obstacle reward.
#include "rl/predict/predicted_reward.hpp"

#include <gtest/gtest.h>

#include <vector>

#include "core/error.hpp"

#include "rl/predict/record.hpp"
#include "sim/reward.hpp"
#include "sim/scripted.hpp"

namespace coadm::rl::predict {

namespace {

// A forest world flown by the scripted potential field, and a graph builder.
struct Case {
  sim::WorldConfig cfg;
  std::unique_ptr<sim::World> w;
  GraphShape shape;
  GraphScale scale;
  sim::PotentialFieldPolicy policy;
  std::unique_ptr<GraphBuilder> builder;
  GraphFrame frame;
};

Case forest() {
  Case c;
  c.cfg = sim::default_world_config(sim::AirframeType::kMultirotor, sim::ScenarioType::kForest);
  c.cfg.scenario.obstacles = 40;
  c.w = std::make_unique<sim::World>(c.cfg, 21);
  c.w->reset(21);
  c.shape = graph_shape(c.cfg, 4);
  c.scale = graph_scale(c.cfg);
  c.policy.configure(c.w->policy_spec());
  c.builder = std::make_unique<GraphBuilder>(c.shape, c.scale);
  return c;
}

// One decision of the scripted potential field for every flying UAV; returns
// each UAV's distance to its final goal slot before it.
std::vector<double> step(sim::World& w, sim::Policy& p) {
  const int n = w.n_uav();
  std::vector<double> before(static_cast<size_t>(n));
  std::vector<float> a(static_cast<size_t>(n * 4), 0.0f);
  for (int i = 0; i < n; ++i) {
    before[static_cast<size_t>(i)] = (w.final_goal(i) - w.state().pos[static_cast<size_t>(i)]).norm();
    if (w.state().status[static_cast<size_t>(i)] != sim::UavStatus::kFlying) continue;
    p.act(w.observation(i), {}, std::span<float>(a).subspan(static_cast<size_t>(i * 4), 4));
  }
  w.step(a);
  return before;
}

}  // namespace

TEST(PredictedReward, NoPredictedMotionGivesTheWorldsDenseTerms) {
  Case c = forest();
  GraphBuilder& b = *c.builder;
  GraphFrame& f = c.frame;
  const std::vector<float> still(static_cast<size_t>(c.shape.nodes() * kTargetSize), 0.0f);
  int checked = 0;
  for (int t = 0; t < 30 && !c.w->episode_over(); ++t) {
    const std::vector<double> before = step(*c.w, c.policy);
    for (int i = 0; i < c.w->n_uav(); ++i) {
      if (c.w->state().status[static_cast<size_t>(i)] != sim::UavStatus::kFlying) continue;
      b.reset();
      b.build(c.w->observation(i).view, f);
      for (int h : {1, 3}) {
        const float* world_terms = c.w->state().reward_terms.data() + static_cast<size_t>(i) * sim::kNumRewardTerms;
        const double want = actual_dense_reward(*c.w, i) - world_terms[sim::kRProgress] +
                            world_terms[sim::kRProgress] / (1.0 + h);
        EXPECT_NEAR(predicted_dense_reward(*c.w, i, f, still, c.scale, before[static_cast<size_t>(i)], h),
                    want, 1e-5)
            << "decision " << t << " UAV " << i << " H " << h;
      }
      ++checked;
    }
  }
  EXPECT_GT(checked, 100);
}

TEST(PredictedReward, APredictedApproachToAnObstacleCostsObstacleReward) {
  Case c = forest();
  GraphBuilder& b = *c.builder;
  GraphFrame& f = c.frame;
  int checked = 0;
  for (int t = 0; t < 200 && !c.w->episode_over() && checked < 20; ++t) {
    const std::vector<double> before = step(*c.w, c.policy);
    for (int i = 0; i < c.w->n_uav(); ++i) {
      if (c.w->state().status[static_cast<size_t>(i)] != sim::UavStatus::kFlying) continue;
      const sim::LocalView& v = c.w->observation(i).view;
      if (v.nearest_obstacles.empty() || v.nearest_obstacles[0].clearance < 1.0) continue;
      b.reset();
      b.build(v, f);
      // Predict the UAV's own node 0.2 m short of the nearest surface.
      const Eigen::Vector3d to = v.nearest_obstacles[0].closest - c.w->state().pos[static_cast<size_t>(i)];
      const Eigen::Vector3d move = to.normalized() * (to.norm() - 0.2);
      const Eigen::Vector3d move_f = formation_to_world(move, -v.formation_heading) / c.scale.position_m;
      std::vector<float> still(static_cast<size_t>(c.shape.nodes() * kTargetSize), 0.0f), toward = still;
      for (int a = 0; a < 3; ++a) toward[static_cast<size_t>(i * kTargetSize + a)] = static_cast<float>(move_f(a));
      std::vector<float> t_still(sim::kNumRewardTerms), t_toward(sim::kNumRewardTerms);
      predicted_dense_reward(*c.w, i, f, still, c.scale, before[static_cast<size_t>(i)], 1, t_still);
      predicted_dense_reward(*c.w, i, f, toward, c.scale, before[static_cast<size_t>(i)], 1, t_toward);
      EXPECT_LT(t_toward[sim::kRObstacle], t_still[sim::kRObstacle] - 1e-3) << "UAV " << i << " at " << t;
      EXPECT_EQ(t_toward[sim::kRGoal], 0.0f);
      ++checked;
    }
  }
  EXPECT_GE(checked, 5);
}

TEST(PredictedReward, ModesParseAndNameTheUnknownOne) {
  EXPECT_EQ(reward_mode_from_string("predicted"), RewardMode::kPredicted);
  EXPECT_EQ(reward_mode_from_string("blend"), RewardMode::kBlend);
  EXPECT_STREQ(to_string(reward_mode_from_string("actual")), "actual");
  try {
    reward_mode_from_string("future");
    FAIL();
  } catch (const UserError& e) {
    EXPECT_NE(std::string(e.what()).find("future"), std::string::npos);
  }
}

}  // namespace coadm::rl::predict
