#include "sim/vec_env.hpp"

#include <gtest/gtest.h>

#include <cstring>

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

}  // namespace coadm::sim
