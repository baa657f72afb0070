// The collector's behaviour schedule with an expert: DAgger mixing flies
// whole episodes by the expert with the configured probability, records who
// flew each finished episode, and otherwise flies the actor.
#include "edgecloud/collector.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <memory>

#include "core/error.hpp"
#include "rl/predict/record.hpp"
#include "sim/config.hpp"
#include "sim/scripted.hpp"

namespace coadm::edgecloud {

using namespace coadm::rl;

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

// The curriculum over obstacle density: the count ramps linearly from the
// start to the world's, newly generated scenarios follow it, the episode
// under way keeps its own, and the items carry each decision's team reward.
TEST(Collector, TheCurriculumRampsTheObstacleCountOfNewScenarios) {
  CollectorConfig c;
  EXPECT_EQ(curriculum_obstacles_at(c, 20, 0), 20);  // off
  c.curriculum_start = 0;
  c.curriculum_steps = 10;
  EXPECT_EQ(curriculum_obstacles_at(c, 20, 0), 0);
  EXPECT_EQ(curriculum_obstacles_at(c, 20, 5), 10);
  EXPECT_EQ(curriculum_obstacles_at(c, 20, 10), 20);
  EXPECT_EQ(curriculum_obstacles_at(c, 20, 1000), 20);
  c.curriculum_start = 30;  // a curriculum may also thin out
  EXPECT_EQ(curriculum_obstacles_at(c, 20, 5), 25);
  // The collector's worlds: 1 s episodes, the ramp over 40 VecEnv steps.
  const sim::WorldConfig world = short_world();
  ASSERT_EQ(world.scenario.obstacles, 10);
  InProcessTransport transport(1 << 20);
  CollectorConfig cc = small_config(3);
  cc.curriculum_start = 0;
  cc.curriculum_steps = 40;
  Collector collector(world, cc, transport, transport);
  // The trees of world 0's scenario (its geofence's two walls come last).
  auto trees = [&] {
    const sim::Scenario& sc = collector.env().world(0).scenario();
    EXPECT_GT(sc.geofence_m, 0.0);
    return sc.field.size() - 2;
  };
  EXPECT_EQ(collector.obstacles(), 0);
  EXPECT_EQ(trees(), 0u);
  transport.publish({1, random_actor(collector.layout().obs_dim).to_bundle().serialize()});
  size_t most = 0;
  float team_sum = 0;
  for (int s = 0; s < 60; ++s) {
    ASSERT_TRUE(collector.step());
    most = std::max(most, trees());
    team_sum += std::abs(collector.env().team_reward()[0]);
    EXPECT_LE(trees(), static_cast<size_t>(curriculum_obstacles_at(cc, 10, s + 1)));
  }
  EXPECT_EQ(collector.obstacles(), 10);
  EXPECT_GT(most, 0u);
  EXPECT_GT(team_sum, 0.0f);  // the swarm's terms reach the collector
  transport.close();
  const SequenceLayout& L = collector.layout();
  float stored = 0;
  while (auto chunk = transport.pop(std::chrono::milliseconds(0))) {
    for (size_t k = 0; k < chunk->items.count; ++k) {
      const float* item = chunk->items.payload.data() + k * L.size();
      for (int f = 0; f < L.frames(); ++f) stored += std::abs(item[L.frame_begin(f) + L.team_off()]);
    }
  }
  EXPECT_GT(stored, 0.0f);
  // A negative count is refused by the world.
  EXPECT_THROW(collector.env().world(0).set_obstacle_count(-1), UserError);
}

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

}  // namespace coadm::edgecloud

// ---- The prediction network at the edge ------------------------------------

namespace coadm::edgecloud {

namespace {

constexpr int kEmbedding = 8;

// A random actor carrying a random predictor whose embedding extends the input.
ActorModel actor_with_predictor(const sim::WorldConfig& world, bool embedding) {
  predict::PredictorShape ps = predict::predictor_shape(world, 4);
  ps.gcn_hidden = 8;
  ps.lstm_hidden = kEmbedding;
  ActorPredictor p{predict::PredictorModel(ps), predict::graph_scale(world), embedding};
  Rng rng(9);
  std::vector<float> w(ps.parameter_count());
  for (float& x : w) x = static_cast<float>(rng.normal() * 0.4);
  p.model.set_parameters(w);
  const int obs = sim::World(world, 1).layout().size + (embedding ? kEmbedding : 0);
  ActorModel m = random_actor(obs);
  m.predictor = std::move(p);
  return m;
}

// beta 0: the world's rewards (mode actual), 1: at the predicted state.
CollectorConfig predictor_config(double reward_blend, bool embedding) {
  CollectorConfig cc = small_config(4);
  cc.num_envs = 1;
  cc.sample = false;  // deterministic behaviour: the actor's own decisions
  cc.predictor.on = true;
  cc.predictor.window = 4;
  cc.predictor.embedding_dim = embedding ? kEmbedding : 0;
  cc.predictor.reward_blend = reward_blend;
  return cc;
}

struct Flight {
  std::vector<std::vector<float>> actions, obs, rewards;  // per decision, world 0
  std::vector<ExperienceChunk> chunks;
};

// Flies `steps` decisions; the loss frames of the items, in decision order.
Flight fly(const CollectorConfig& cc, const ActorModel& actor, int steps) {
  const sim::WorldConfig world = short_world();
  InProcessTransport transport(1 << 20);
  Collector collector(world, cc, transport, transport);
  EXPECT_EQ(collector.layout().obs_dim, actor.shape().obs_dim);
  transport.publish({1, actor.to_bundle().serialize()});
  for (int s = 0; s < steps; ++s) EXPECT_TRUE(collector.step());
  transport.close();
  Flight f;
  const SequenceLayout& L = collector.layout();
  const size_t n = static_cast<size_t>(L.n), od = static_cast<size_t>(L.obs_dim), A = 4;
  while (auto chunk = transport.pop(std::chrono::milliseconds(0))) {
    const SequenceItems& it = chunk->items;
    for (size_t k = 0; k < it.count; ++k) {
      const float* item = it.payload.data() + k * L.size();
      for (int fr_i = L.burn_in; fr_i < L.burn_in + L.length; ++fr_i) {
        const float* fr = item + L.frame_begin(fr_i);
        if (fr[L.step_ok_off()] == 0.0f) continue;
        f.actions.emplace_back(fr + L.action_off(), fr + L.action_off() + n * A);
        f.obs.emplace_back(fr + L.obs_off(), fr + L.obs_off() + n * od);
        f.rewards.emplace_back(fr + L.reward_off(), fr + L.reward_off() + n);
      }
    }
    f.chunks.push_back(std::move(*chunk));
  }
  return f;
}

}  // namespace

// The edge's batched predictor and actor decide exactly what the deployed
// actor file decides, UAV by UAV, through ActorPolicy (the path of the
// evaluation harness and the onboard module): the same actions on the same
// world, and the stored observation ends with a non-zero embedding.
TEST(Collector, WithThePredictorTheEdgeDecidesAsTheDeployedActor) {
  const sim::WorldConfig world = short_world();
  const ActorModel actor = actor_with_predictor(world, true);
  // 12 steps: the first episode (10 decisions) has ended and its items are out.
  const Flight f = fly(predictor_config(0.0, true), actor, 12);
  ASSERT_GE(f.actions.size(), 8u);

  sim::World w(world, 4);  // the collector's world 0 (VecEnv seeds seed + m)
  w.reset();
  ActorModel loaded = ActorModel::from_bundle(Bundle::parse(actor.to_bundle().serialize(), "test"), "test");
  ASSERT_TRUE(loaded.predictor.has_value());
  ActorPolicy policy(std::move(loaded));
  policy.configure(w.policy_spec());
  const int n = w.n_uav();
  std::vector<float> rec(static_cast<size_t>(n * policy.recurrent_size())), act(static_cast<size_t>(n * 4));
  for (int i = 0; i < n; ++i) {
    policy.reset(i, std::span<float>(rec).subspan(static_cast<size_t>(i * policy.recurrent_size()),
                                                  static_cast<size_t>(policy.recurrent_size())));
  }
  const size_t od = static_cast<size_t>(actor.shape().obs_dim), wod = od - kEmbedding;
  double embedding_norm = 0;
  for (int t = 0; t < 8; ++t) {
    for (int i = 0; i < n; ++i) {
      if (w.state().status[static_cast<size_t>(i)] != sim::UavStatus::kFlying) continue;
      const sim::Observation o = w.observation(i);
      std::span<float> a(act.data() + i * 4, 4);
      policy.act(o, std::span<float>(rec).subspan(static_cast<size_t>(i * policy.recurrent_size()),
                                                  static_cast<size_t>(policy.recurrent_size())), a);
      for (size_t d = 0; d < 4; ++d) {
        ASSERT_NEAR(a[d], f.actions[static_cast<size_t>(t)][static_cast<size_t>(i) * 4 + d], 1e-4)
            << "decision " << t << " UAV " << i;
      }
      for (size_t d = 0; d < wod; ++d) {
        ASSERT_EQ(o.features[d], f.obs[static_cast<size_t>(t)][static_cast<size_t>(i) * od + d]);
      }
      for (size_t d = wod; d < od; ++d) {
        embedding_norm += std::abs(f.obs[static_cast<size_t>(t)][static_cast<size_t>(i) * od + d]);
      }
    }
    w.step(act);
  }
  EXPECT_GT(embedding_norm, 1e-3);
}

// Every UAV's frames reach the learner in pieces of consecutive frames of
// its own graph; across the pieces of a flight each frame with a later frame
// starts exactly one window (no gap, no repeat at the seams). The predicted
// reward changes the rewards of the same decisions and nothing else.
TEST(Collector, PredictorFlightsAndPredictedRewards) {
  const sim::WorldConfig world = short_world();
  const ActorModel actor = actor_with_predictor(world, false);
  const CollectorConfig cc = predictor_config(0.0, false);
  const Flight actual = fly(cc, actor, 40);
  const Flight predicted = fly(predictor_config(1.0, false), actor, 40);
  const double dt = world.episode.decision_dt_s;
  std::vector<double> last_start(7, -1.0);  // per UAV: time of its last window start
  int windows = 0, flights = 0;
  for (const ExperienceChunk& c : actual.chunks) {
    for (const GraphSegment& g : c.graph_segments) {
      const auto& fr = g.frames;
      ASSERT_LT(g.first + cc.predictor.horizon, static_cast<int>(fr.size()));
      ASSERT_LE(g.first, cc.predictor.window - 1);  // only the history the windows need
      int self = -1;
      for (int q = 0; q < 7; ++q) {
        if (fr[0].x[static_cast<size_t>(q * predict::NodeFeature::kSize + predict::NodeFeature::kType)] == 1.0f) self = q;
      }
      ASSERT_GE(self, 0);
      for (size_t k = 1; k < fr.size(); ++k) {
        ASSERT_NEAR(fr[k].time_s - fr[k - 1].time_s, dt, 1e-9);
        ASSERT_EQ(fr[k].mask[static_cast<size_t>(self)], 1.0f);  // the UAV itself is always there
        ASSERT_EQ(fr[k].ids[static_cast<size_t>(self)], self);
      }
      const double start = fr[static_cast<size_t>(g.first)].time_s;
      const bool new_flight = g.first == 0 && fr[0].time_s < 1e-9;
      if (new_flight) ++flights;
      else EXPECT_NEAR(start, last_start[static_cast<size_t>(self)] + dt, 1e-9) << "seam of UAV " << self;
      const int here = static_cast<int>(fr.size()) - cc.predictor.horizon - g.first;
      windows += here;
      last_start[static_cast<size_t>(self)] = start + (here - 1) * dt;
    }
  }
  EXPECT_GE(flights, 7 * 3);  // 40 decisions of 10-decision episodes
  EXPECT_GT(windows, 7 * 30);
  ASSERT_EQ(actual.actions, predicted.actions);  // rewards do not change behaviour
  ASSERT_EQ(actual.rewards.size(), predicted.rewards.size());
  int changed = 0, total = 0;
  for (size_t t = 0; t < actual.rewards.size(); ++t) {
    for (size_t i = 0; i < actual.rewards[t].size(); ++i) {
      ASSERT_TRUE(std::isfinite(predicted.rewards[t][i]));
      if (actual.rewards[t][i] == 0.0f) continue;  // not flying
      ++total;
      changed += std::abs(actual.rewards[t][i] - predicted.rewards[t][i]) > 1e-6f;
    }
  }
  EXPECT_GT(changed, total / 2) << changed << " of " << total;
}

}  // namespace coadm::edgecloud

namespace coadm::edgecloud {

// An edge of a distributed run: its schedules follow the whole run's world
// decisions as the learner reports them, never going back; the final
// snapshot stops it; for_worlds converts the run's schedules to VecEnv steps.
TEST(Collector, AnEdgesSchedulesFollowTheLearnersClockAndTheFinalActorStopsIt) {
  const sim::WorldConfig world = short_world();
  InProcessTransport transport(1 << 20);
  CollectorConfig cc = small_config(5);
  cc.follow_learner_clock = true;
  cc.poll_every = 1;
  Collector collector(world, cc, transport, transport);
  const std::string actor = random_actor(collector.layout().obs_dim).to_bundle().serialize();
  PolicySnapshot p{1, actor};
  p.env_steps = 0;
  transport.publish(p);
  ASSERT_TRUE(collector.step());
  EXPECT_EQ(collector.schedule_step(), 1);
  p.version = 2;
  p.env_steps = 8000;  // other edges took 8000 world decisions: 4000 VecEnv steps of 2 worlds
  transport.publish(p);
  ASSERT_TRUE(collector.step());  // polls, then steps
  EXPECT_EQ(collector.schedule_step(), 4001);
  p.version = 3;
  p.env_steps = 10;  // an older count never moves the clock back
  transport.publish(p);
  ASSERT_TRUE(collector.step());
  EXPECT_EQ(collector.schedule_step(), 4002);
  p.version = 4;
  p.final = true;
  transport.publish(p);
  EXPECT_FALSE(collector.step());
  EXPECT_TRUE(collector.finished());
  EXPECT_FALSE(collector.step());

  // The in-process collector keeps its own clock.
  InProcessTransport local(1 << 20);
  Collector own(world, small_config(6), local, local);
  PolicySnapshot q{1, actor};
  q.env_steps = 8000;
  local.publish(q);
  ASSERT_TRUE(own.step());
  EXPECT_EQ(own.schedule_step(), 1);

  CollectorConfig run;
  run.random_steps = 4000;
  run.demo_steps = 800;
  run.epsilon_decay_steps = 1000;
  const CollectorConfig four = for_worlds(run, 4, 1203);
  EXPECT_EQ(four.num_envs, 4);
  EXPECT_EQ(four.step0, 300);
  EXPECT_EQ(four.random_steps, 1000);
  EXPECT_EQ(four.demo_steps, 200);
  EXPECT_EQ(four.epsilon_decay_steps, 250);
}

}  // namespace coadm::edgecloud
