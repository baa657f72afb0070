// The collector's behaviour schedule with an expert: DAgger mixing flies
// whole episodes by the expert with the configured probability, records who
// flew each finished episode, and otherwise flies the actor.
#include "rl/collector.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <memory>

#include "sim/config.hpp"
#include "sim/scripted.hpp"

namespace coadm::rl {

namespace {

constexpr int kHidden = 16;

sim::WorldConfig short_world() {
  sim::WorldConfig w = sim::resolve_world_config("multirotor", "forest", 10);
  w.episode.time_limit_s = 1.0;  // 10 decisions: many episodes end in a short test
  return w;
}

ActorModel random_actor(int obs_dim) {
  ActorModel m(ActorShape{obs_dim, 7, kHidden, 4});
  Rng rng(5);
  std::vector<float> p(m.shape().parameter_count());
  for (float& x : p) x = static_cast<float>(rng.normal() * 0.3);
  m.set_parameters(p);
  m.airframe = "multirotor";
  return m;
}

// Two single-threaded worlds, short chunks, the test actor's GRU width.
CollectorConfig small_config(uint64_t seed) {
  CollectorConfig cc;
  cc.num_envs = 2;
  cc.threads = 1;
  cc.seed = seed;
  cc.chunk_steps = 4;
  cc.hidden = kHidden;
  return cc;
}

std::unique_ptr<sim::Policy> make_expert() { return std::make_unique<sim::PotentialFieldPolicy>(); }

struct Collected {
  int frames = 0, expert_frames = 0;  // flying-UAV decisions; those equal to the expert's label
  int episodes = 0, by_expert = 0;
};

Collected collect(double share, int steps) {
  const sim::WorldConfig world = short_world();
  InProcessTransport transport(1 << 20);
  CollectorConfig cc = small_config(3);
  cc.expert_share = share;
  cc.make_expert = make_expert;
  Collector collector(world, cc, transport, transport);
  transport.publish({1, random_actor(collector.layout().obs_dim).to_bundle().serialize()});
  for (int s = 0; s < steps; ++s) EXPECT_TRUE(collector.step());
  transport.close();
  Collected c;
  const SequenceLayout& L = collector.layout();
  const auto A = static_cast<size_t>(L.action_dim);
  while (auto chunk = transport.pop(std::chrono::milliseconds(0))) {
    EXPECT_TRUE(chunk->by_expert.empty() || chunk->by_expert.size() == chunk->episodes.size());
    c.episodes += static_cast<int>(chunk->episodes.size());
    for (char b : chunk->by_expert) c.by_expert += b != 0;
    const SequenceItems& it = chunk->items;
    for (size_t k = 0; k < it.count; ++k) {
      const float* item = it.payload.data() + k * L.size();
      for (int f = L.burn_in; f < L.burn_in + L.length; ++f) {
        const float* fr = item + L.frame_begin(f);
        if (fr[L.step_ok_off()] == 0.0f) continue;
        for (int i = 0; i < L.n; ++i) {
          if (fr[L.alive_off() + static_cast<size_t>(i)] == 0.0f) continue;
          const float* a = fr + L.action_off() + static_cast<size_t>(i) * A;
          const float* e = fr + L.expert_off() + static_cast<size_t>(i) * A;
          bool same = true;
          for (size_t d = 0; d < A; ++d) same = same && a[d] == e[d];
          ++c.frames;
          c.expert_frames += same;
        }
      }
    }
  }
  return c;
}

}  // namespace

TEST(Collector, AnExpertShareOfOneFliesEveryEpisodeByTheExpert) {
  const Collected c = collect(1.0, 60);
  ASSERT_GT(c.frames, 100);
  EXPECT_EQ(c.expert_frames, c.frames);
  ASSERT_GT(c.episodes, 4);
  EXPECT_EQ(c.by_expert, c.episodes);
}

TEST(Collector, WithoutAnExpertShareTheActorFlies) {
  const Collected c = collect(0.0, 60);
  ASSERT_GT(c.frames, 100);
  EXPECT_LT(c.expert_frames, c.frames / 10);  // a random actor seldom matches the planner
  ASSERT_GT(c.episodes, 4);
  EXPECT_EQ(c.by_expert, 0);
}

TEST(Collector, AnExpertShareDrawsWholeEpisodes) {
  const Collected c = collect(0.5, 400);
  ASSERT_GE(c.episodes, 60);
  const double share = static_cast<double>(c.by_expert) / c.episodes;
  EXPECT_GT(share, 0.3);
  EXPECT_LT(share, 0.7);
  // Decisions match the expert in the expert's episodes only: the share of
  // matching decisions follows the share of episodes.
  const double frames = static_cast<double>(c.expert_frames) / c.frames;
  EXPECT_NEAR(frames, share, 0.15);
}

// Replays every item through the actor from its stored GRU state: the share
// of flying-UAV decisions whose recorded action is the deterministic one.
double deterministic_share(bool sample) {
  const sim::WorldConfig world = short_world();
  InProcessTransport transport(1 << 20);
  CollectorConfig cc = small_config(4);
  cc.sample = sample;
  Collector collector(world, cc, transport, transport);
  const ActorModel actor = random_actor(collector.layout().obs_dim);
  transport.publish({1, actor.to_bundle().serialize()});
  for (int s = 0; s < 40; ++s) EXPECT_TRUE(collector.step());
  transport.close();
  const SequenceLayout& L = collector.layout();
  const auto n = static_cast<size_t>(L.n), A = static_cast<size_t>(L.action_dim),
             od = static_cast<size_t>(L.obs_dim);
  std::vector<int> ids(n);
  for (size_t i = 0; i < n; ++i) ids[i] = static_cast<int>(i);
  std::vector<float> h(n * kHidden), a(n * A);
  int frames = 0, same = 0;
  while (auto chunk = transport.pop(std::chrono::milliseconds(0))) {
    const SequenceItems& it = chunk->items;
    for (size_t k = 0; k < it.count; ++k) {
      const float* item = it.payload.data() + k * L.size();
      std::copy_n(item, h.size(), h.begin());
      for (int f = 0; f < L.burn_in + L.length; ++f) {
        const float* fr = item + L.frame_begin(f);
        if (fr[L.frame_ok_off()] == 0.0f) continue;
        actor.act(std::span<const float>(fr + L.obs_off(), n * od), ids, h, a, nullptr);
        if (f < L.burn_in || fr[L.step_ok_off()] == 0.0f) continue;
        for (size_t i = 0; i < n; ++i) {
          if (fr[L.alive_off() + i] == 0.0f) continue;
          bool eq = true;
          for (size_t d = 0; d < A; ++d) eq = eq && std::abs(fr[L.action_off() + i * A + d] - a[i * A + d]) < 1e-6f;
          ++frames;
          same += eq;
        }
      }
    }
  }
  EXPECT_GT(frames, 100);
  return frames > 0 ? static_cast<double>(same) / frames : 0.0;
}

TEST(Collector, WithoutSamplingTheBehaviourIsTheDeterministicAction) {
  EXPECT_EQ(deterministic_share(false), 1.0);
  EXPECT_LT(deterministic_share(true), 0.1);
}

TEST(Collector, TheExpertShareDecaysLinearly) {
  const sim::WorldConfig world = short_world();
  InProcessTransport transport;
  CollectorConfig cc = small_config(1);
  cc.expert_share = 0.6;
  cc.expert_share_decay_steps = 100;
  cc.make_expert = make_expert;
  const Collector collector(world, cc, transport, transport);
  EXPECT_DOUBLE_EQ(collector.expert_share_at(0), 0.6);
  EXPECT_DOUBLE_EQ(collector.expert_share_at(50), 0.3);
  EXPECT_DOUBLE_EQ(collector.expert_share_at(100), 0.0);
  EXPECT_DOUBLE_EQ(collector.expert_share_at(1000), 0.0);
}

}  // namespace coadm::rl
