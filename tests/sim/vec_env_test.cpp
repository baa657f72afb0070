#include "sim/vec_env.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>

#include "support/world_test_access.hpp"

namespace coadm::sim {

namespace {
WorldConfig small() {
  WorldConfig c = default_world_config(AirframeType::kMultirotor, ScenarioType::kForest);
  c.scenario.obstacles = 15;
  c.episode.time_limit_s = 3;
  return c;
}
std::vector<float> run(int threads, int steps) {
  VecEnv env(small(), 4, 100, threads);
  env.reset();
  std::vector<float> trace, acts(4 * 7 * 4);
  for (int k = 0; k < steps; ++k) {
    for (size_t j = 0; j < acts.size(); ++j) acts[j] = std::sin(0.1f * static_cast<float>(k + j));
    env.step(acts);
    trace.insert(trace.end(), env.obs().begin(), env.obs().end());
    trace.insert(trace.end(), env.reward().begin(), env.reward().end());
  }
  return trace;
}
}  // namespace

TEST(VecEnv, SameResultWhateverTheThreadCount) {
  const auto a = run(1, 50), b = run(2, 50);
  ASSERT_EQ(a.size(), b.size());
  EXPECT_EQ(std::memcmp(a.data(), b.data(), a.size() * sizeof(float)), 0);
}

TEST(VecEnv, WorldsAreSeededSeedPlusIndexAndAutoReset) {
  VecEnv env(small(), 3, 7, 2);
  env.reset();
  for (int m = 0; m < 3; ++m) {
    World solo(small(), 7 + static_cast<uint64_t>(m));  // constructed = first episode
    solo.reset();                                          // the env's reset() is the second
    EXPECT_EQ(env.world(m).scenario_seed(), solo.scenario_seed());
  }
  // Observations of env m live in the batch buffer.
  const auto obs = env.world(1).features();
  EXPECT_EQ(obs.data(), env.obs().data() + 7 * env.obs_dim());
  std::vector<float> acts(3 * 7 * 4, 0.0f);
  int ended = 0;
  for (int k = 0; k < 30; ++k) {  // time limit 3 s = 30 decisions
    env.step(acts);
    ended += static_cast<int>(env.finished().size());
  }
  EXPECT_EQ(ended, 3);
  for (int m = 0; m < 3; ++m) {
    EXPECT_EQ(env.ended()[static_cast<size_t>(m)], 1);
    EXPECT_FALSE(env.world(m).episode_over());  // already reset
    EXPECT_EQ(env.world(m).state().decision, 0);
  }
  EXPECT_EQ(env.finished()[0].end, EpisodeEnd::kTimeout);
  EXPECT_EQ(env.total_steps(), 90);
}

// The danger flag comes only from UAVs flying during the decision: UAV 0
// flies into a tree and stays there (its last clearance was below c0) while
// UAV 1 hovers clear of everything; later decisions are not "danger".
TEST(VecEnv, DangerOnlyFromUavsFlyingDuringTheDecision) {
  WorldConfig c = default_world_config(AirframeType::kMultirotor, ScenarioType::kOpen);
  c.episode.n_uav = 2;
  c.episode.time_limit_s = 10;
  c.formation.shape = FormationShape::kCustom;
  c.formation.custom_slots = {Eigen::Vector3d::Zero(), Eigen::Vector3d(0, -8, 0)};  // at y = +-4
  c.scenario.clear_margin_m = 1.0;
  ObstacleSpec tree;
  tree.shape = "cylinder";
  tree.position = {12, 4, 0};  // ahead of UAV 0, out of UAV 1's sensing range
  tree.radius_m = 1.0;
  tree.height_m = 20;
  c.scenario.extra.push_back(tree);
  VecEnv env(c, 1, 1, 1);
  env.reset();
  const std::vector<float> acts = {1, 0, 0, 0, 0, 0, 0, 0};  // UAV 0 forward, UAV 1 hovers
  int crash_decision = -1, after = 0;
  for (int k = 0; k < 80 && !env.ended()[0]; ++k) {
    env.step(acts);
    const WorldState& s = env.world(0).state();
    if (crash_decision < 0 && s.status[0] == UavStatus::kCrashed) {
      crash_decision = k;
      EXPECT_EQ(s.cause[0], CrashCause::kObstacle);
      EXPECT_EQ(env.danger()[0], 1);  // the crash itself is danger
      EXPECT_LT(s.clearance_m[0], c.reward.safe_distance_m);
    } else if (crash_decision >= 0) {
      ++after;
      EXPECT_EQ(env.danger()[0], 0) << "decision " << k;
      EXPECT_EQ(env.danger()[1], 0) << "decision " << k;
      EXPECT_EQ(s.status[1], UavStatus::kFlying);
    }
  }
  ASSERT_GT(crash_decision, 0);
  EXPECT_GT(after, 10);
}

// A numerical blow-up (injected NaN state) is counted, ends that world's
// episode at once (the world is reset) and no buffer sees a non-finite value.
TEST(VecEnv, NumericalBlowUpIsCountedTheWorldResetAndBuffersFinite) {
  VecEnv env(small(), 2, 11, 1);
  env.reset();
  std::vector<float> acts(2 * 7 * 4, 0.0f);
  for (int k = 0; k < 3; ++k) env.step(acts);
  EXPECT_EQ(env.numerical_failures(), 0);
  WorldTestAccess::inject_blowup(env.world(1), 4);
  env.step(acts);
  EXPECT_EQ(env.ended()[0], 0);
  EXPECT_EQ(env.ended()[1], 1);
  ASSERT_EQ(env.finished().size(), 1u);
  const EpisodeSummary& e = env.finished()[0];
  EXPECT_EQ(e.env, 1);
  EXPECT_EQ(e.end, EpisodeEnd::kCrash);
  EXPECT_EQ(e.numerical_failures, 1);
  EXPECT_EQ(e.crashes[static_cast<size_t>(CrashCause::kNumerical)], 1);
  EXPECT_EQ(e.uavs_crashed, 1);
  EXPECT_EQ(env.numerical_failures(), 1);
  EXPECT_EQ(env.world(1).state().decision, 0);  // reset at once
  EXPECT_EQ(env.world(1).state().numerical_failures, 0);
  auto all_finite = [](auto xs) {
    for (float x : xs) {
      if (!std::isfinite(x)) return false;
    }
    return true;
  };
  EXPECT_TRUE(all_finite(env.obs()));
  EXPECT_TRUE(all_finite(env.state()));
  EXPECT_TRUE(all_finite(env.reward()));
  EXPECT_TRUE(all_finite(env.final_obs()));
  EXPECT_TRUE(all_finite(env.final_state()));
  // The terminal observation of env 1 is there (not a blank row).
  const size_t od = 7 * static_cast<size_t>(env.obs_dim());
  float mag = 0;
  for (size_t j = od; j < 2 * od; ++j) mag += std::abs(env.final_obs()[j]);
  EXPECT_GT(mag, 1.0f);
  env.step(acts);
  EXPECT_EQ(env.ended()[1], 0);
  EXPECT_EQ(env.numerical_failures(), 1);
}

}  // namespace coadm::sim
