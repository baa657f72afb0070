// The learned baselines' defining mechanics (rl/learn/baselines.hpp): double-Q
// target selection, dueling aggregation and its export, target policy
// smoothing, delayed actor and target updates, the centralized critics'
// inputs, the epsilon-greedy behaviour and its schedule; every learner
// updates finitely, skips a NaN batch, round-trips its state and refuses
// another algorithm's.
#include "rl/learn/baselines.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <algorithm>
#include <map>

#include "core/error.hpp"
#include "core/rng.hpp"
#include "edgecloud/collector.hpp"
#include "rl/discrete_actions.hpp"
#include "rl/learn/baseline_math.hpp"
#include "rl/nets/nets.hpp"
#include "support/learner_batch.hpp"

namespace coadm::rl {

using edgecloud::CollectorConfig;  // the exploration schedule is the collector's
using edgecloud::epsilon_at;

namespace {

SequenceLayout layout(int obs_dim = 12) { return testing::small_layout(obs_dim); }

// A batch whose stored actions are rows of the discrete table (what a Q-head
// actor flies), or any actions in [-1, 1].
struct Fixture : testing::LearnerBatch {
  Fixture(const SequenceLayout& l, bool discrete, int count = 8) : LearnerBatch(l, count) {
    if (!discrete) return;
    Rng rng(3);
    const auto table = discrete_actions();
    for (int s = 0; s < count; ++s) {
      for (int f = 0; f < L.frames(); ++f) {
        float* fr = batch.data() + static_cast<size_t>(s) * L.size() + L.frame_begin(f);
        for (int i = 0; i < L.n; ++i) {
          const auto& row = table[static_cast<size_t>(rng.below(kDiscreteActions))];
          std::copy(row.begin(), row.end(), fr + L.action_off() + static_cast<size_t>(i * L.action_dim));
        }
      }
    }
  }
};

LearnerConfig config(const std::string& algo) {
  LearnerConfig c;
  c.algo = algo;
  c.critic_width = 32;
  c.qmix_hidden = 16;
  return c;
}

using testing::actor_params;

}  // namespace

TEST(Baselines, DoubleQTheOnlineNetworkSelectsTheTargetEvaluates) {
  // Online prefers action 2, the target prefers action 0: the value is the target's at 2.
  const torch::Tensor online = torch::tensor({{0.1f, 0.2f, 0.9f}, {0.5f, 0.1f, 0.0f}});
  const torch::Tensor target = torch::tensor({{5.0f, 1.0f, 2.0f}, {3.0f, 7.0f, 1.0f}});
  const torch::Tensor v = baseline::double_q_value(online, target);
  EXPECT_FLOAT_EQ(v[0].item<float>(), 2.0f);
  EXPECT_FLOAT_EQ(v[1].item<float>(), 3.0f);
  // Not the max of the target (plain DQN's target would be 5 and 7).
  EXPECT_LT(v[0].item<float>(), target[0].max().item<float>());
}

TEST(Baselines, DuelingAggregationAndItsFoldedExport) {
  torch::manual_seed(2);
  const int od = 10, n = 3, H = 16;
  for (bool dueling : {true, false}) {
    RecurrentQ q(od, n, H, kDiscreteActions, dueling);
    const int B = 5;
    const torch::Tensor obs = torch::randn({B, od}), h = torch::randn({B, H}) * 0.3;
    const torch::Tensor ids = torch::tensor({0, 1, 2, 0, 1}, torch::kInt64);
    const QOutput out = q->forward(obs, ids, h);
    ASSERT_EQ(out.q.size(1), kDiscreteActions);
    if (dueling) {
      const auto [v, a] = q->streams(out.hidden);
      // Q = V + A - mean A: the mean over actions is V, the differences are A's.
      EXPECT_TRUE(torch::allclose(out.q.mean(1, true), v, 1e-5, 1e-5));
      EXPECT_TRUE(torch::allclose(out.q - out.q.mean(1, true), a - a.mean(1, true), 1e-5, 1e-5));
    }
    // The torch-free Q head gives the same values (dueling folded into one layer).
    ActorModel m(ActorShape{od, n, H, 4, kDiscreteActions});
    export_q_weights(*q, m);
    std::vector<float> o(obs.data_ptr<float>(), obs.data_ptr<float>() + obs.numel());
    std::vector<float> hv(h.data_ptr<float>(), h.data_ptr<float>() + h.numel());
    std::vector<float> qv(static_cast<size_t>(B * kDiscreteActions));
    const std::vector<int> agents = {0, 1, 2, 0, 1};
    m.q_values(o, agents, hv, qv);
    const torch::Tensor want = out.q.detach().contiguous();
    for (int k = 0; k < B * kDiscreteActions; ++k) {
      EXPECT_NEAR(qv[static_cast<size_t>(k)], want.data_ptr<float>()[k], 1e-4) << "dueling " << dueling;
    }
    // act() flies the greedy row of the table.
    std::vector<float> hv2(h.data_ptr<float>(), h.data_ptr<float>() + h.numel()), action(B * 4);
    m.act(o, agents, hv2, action, nullptr);
    for (int b = 0; b < B; ++b) {
      const int k = static_cast<int>(want[b].argmax().item<int64_t>());
      for (int j = 0; j < 4; ++j) {
        EXPECT_EQ(action[static_cast<size_t>(b * 4 + j)], discrete_actions()[static_cast<size_t>(k)][static_cast<size_t>(j)]);
      }
    }
  }
}

TEST(Baselines, TheDiscreteTableIsFeasibleAndRecoverable) {
  const auto table = discrete_actions();
  ASSERT_EQ(static_cast<int>(table.size()), kDiscreteActions);
  for (int k = 0; k < kDiscreteActions; ++k) {
    for (float a : table[static_cast<size_t>(k)]) {
      EXPECT_GE(a, -1.0f);
      EXPECT_LE(a, 1.0f);
    }
    EXPECT_EQ(nearest_discrete_action(table[static_cast<size_t>(k)]), k);
    for (int j = 0; j < k; ++j) EXPECT_NE(table[static_cast<size_t>(j)], table[static_cast<size_t>(k)]);
  }
  // Full speed straight ahead, no yaw, is in the table.
  const std::array<float, 4> ahead = {1, 0, 0, 0};
  EXPECT_EQ(table[static_cast<size_t>(nearest_discrete_action(ahead))], ahead);
}

TEST(Baselines, EpsilonGreedyBehaviourAndSchedule) {
  CollectorConfig c;
  c.epsilon_start = 1.0;
  c.epsilon_final = 0.1;
  c.epsilon_decay_steps = 100;
  EXPECT_DOUBLE_EQ(epsilon_at(c, 0), 1.0);
  EXPECT_NEAR(epsilon_at(c, 50), 0.55, 1e-12);
  EXPECT_NEAR(epsilon_at(c, 100), 0.1, 1e-12);
  EXPECT_NEAR(epsilon_at(c, 10000), 0.1, 1e-12);
  c.epsilon_decay_steps = 0;
  EXPECT_DOUBLE_EQ(epsilon_at(c, 0), 0.1);
  // A Q-head actor: epsilon 0 is greedy, epsilon 1 spreads over the table.
  torch::manual_seed(4);
  RecurrentQ q(6, 1, 8, kDiscreteActions, false);
  ActorModel m(ActorShape{6, 1, 8, 4, kDiscreteActions});
  export_q_weights(*q, m);
  const std::vector<float> obs = {0.1f, -0.2f, 0.3f, 0.0f, 0.5f, -0.1f};
  const std::vector<int> id = {0};
  Rng rng(9);
  auto pick = [&](double eps) {
    std::vector<float> h(8, 0.0f), a(4);
    m.act(obs, id, h, a, &rng, eps);
    return nearest_discrete_action(a);
  };
  const int greedy = pick(0.0);
  std::map<int, int> seen;
  int greedy_count = 0;
  for (int k = 0; k < 2000; ++k) {
    EXPECT_EQ(pick(0.0), greedy);
    const int r = pick(1.0);
    ++seen[r];
    greedy_count += r == greedy;
  }
  EXPECT_EQ(static_cast<int>(seen.size()), kDiscreteActions);
  EXPECT_LT(greedy_count, 2000 / kDiscreteActions * 3);  // about 1 in 45
}

TEST(Baselines, TargetPolicySmoothingStaysWithinItsClip) {
  torch::manual_seed(5);
  const torch::Tensor mean = torch::randn({64, 4}) * 2;
  const torch::Tensor a = baseline::smoothed_target_action(mean, 0.5, 0.2);
  EXPECT_LE((a - torch::tanh(mean)).abs().max().item<float>(), 0.2f + 1e-6f);
  EXPECT_LE(a.abs().max().item<float>(), 1.0f);
  EXPECT_GT((a - torch::tanh(mean)).abs().mean().item<float>(), 0.01f);  // noise was added
  EXPECT_TRUE(torch::allclose(baseline::smoothed_target_action(mean, 0.0, 0.2), torch::tanh(mean)));
}

TEST(Baselines, CentralizedCriticsSeeTheStateAndEveryAction) {
  const torch::Tensor state = torch::arange(2 * 3, torch::kFloat32).view({2, 3});
  const torch::Tensor actions = 100 + torch::arange(2 * 2 * 4, torch::kFloat32).view({2, 2, 4});
  const torch::Tensor x = baseline::critic_input(state, actions);
  ASSERT_EQ(x.size(1), 3 + 2 * 4);
  EXPECT_TRUE(torch::equal(x.slice(1, 0, 3), state));
  EXPECT_TRUE(torch::equal(x.slice(1, 3, 7), actions.select(1, 0)));
  EXPECT_TRUE(torch::equal(x.slice(1, 7, 11), actions.select(1, 1)));
  // Agent i's actor loss: its own action from the policy, the others' as stored.
  const torch::Tensor policy = -actions;
  const torch::Tensor mixed = baseline::own_action_substituted(actions, policy);  // (n, B, n, A)
  for (int i = 0; i < 2; ++i) {
    for (int j = 0; j < 2; ++j) {
      const torch::Tensor got = mixed.select(0, i).select(1, j);
      EXPECT_TRUE(torch::equal(got, i == j ? policy.select(1, j) : actions.select(1, j))) << i << " " << j;
    }
  }
}

TEST(Baselines, MatdDelaysTheActorAndTargetsMaddpgDoesNot) {
  for (const std::string algo : {"matd3", "maddpg"}) {
    Fixture fx(layout(), false);
    LearnerConfig cfg = config(algo);
    cfg.policy_delay = 2;
    DeterministicLearner l(cfg, fx.L);
    const std::vector<float> a0 = actor_params(l);
    const double t0 = l.target_checksum(), p0 = l.parameter_checksum();
    const UpdateStats s1 = l.update(fx.batch, fx.w, fx.on, fx.sn, fx.td);
    ASSERT_FALSE(s1.skipped);
    EXPECT_NE(l.parameter_checksum(), p0);  // the critics moved
    if (algo == "matd3") {
      EXPECT_TRUE(actor_params(l) == a0) << "the actor moved on a critic-only update";
      EXPECT_EQ(l.target_checksum(), t0);
      l.update(fx.batch, fx.w, fx.on, fx.sn, fx.td);
    }
    EXPECT_FALSE(actor_params(l) == a0) << algo;
    EXPECT_NE(l.target_checksum(), t0) << algo;
    EXPECT_TRUE(std::isfinite(s1.critic_loss));
    for (float t : fx.td) EXPECT_TRUE(std::isfinite(t) && t >= 0);
  }
}

TEST(Baselines, EveryLearnerUpdatesSkipsNaNAndRoundTrips) {
  for (const std::string algo : {"qmix", "ma2d3qn", "matd3", "maddpg"}) {
    SCOPED_TRACE(algo);
    const bool discrete = is_value_based(algo);
    Fixture fx(layout(), discrete);
    auto a = make_learner(config(algo), fx.L);
    EXPECT_EQ(a->actor_shape().q_actions, discrete ? kDiscreteActions : 0);
    const std::vector<float> before = actor_params(*a);
    // The learning-rate schedule's factor 0 moves no weight.
    UpdateOptions frozen;
    frozen.lr_scale = 0.0;
    // (The checksum holds the target networks too, whose soft update rounds.)
    const double start = a->parameter_checksum(), tolerance = 1e-6 * std::abs(start);
    ASSERT_FALSE(a->update(fx.batch, fx.w, fx.on, fx.sn, fx.td, frozen).skipped);
    EXPECT_TRUE(actor_params(*a) == before);
    EXPECT_NEAR(a->parameter_checksum(), start, tolerance);
    for (int k = 0; k < 4; ++k) {
      const UpdateStats s = a->update(fx.batch, fx.w, fx.on, fx.sn, fx.td);
      ASSERT_FALSE(s.skipped);
      EXPECT_TRUE(std::isfinite(s.critic_loss) && std::isfinite(s.q_mean) && std::isfinite(s.td_mean));
    }
    EXPECT_FALSE(actor_params(*a) == before);
    EXPECT_GT(std::abs(a->parameter_checksum() - start), 10 * tolerance);
    // A NaN loss changes nothing and is counted.
    const double sum = a->parameter_checksum();
    a->inject_nan_for_test();
    EXPECT_TRUE(a->update(fx.batch, fx.w, fx.on, fx.sn, fx.td).skipped);
    EXPECT_EQ(a->parameter_checksum(), sum);
    EXPECT_EQ(a->skipped(), 1u);
    // State round trip: the next update is identical.
    const std::string bytes = a->save();
    auto b = make_learner(config(algo), fx.L);
    b->load(bytes, "ckpt");
    EXPECT_EQ(b->updates(), 5u);
    EXPECT_EQ(b->parameter_checksum(), a->parameter_checksum());
    torch::manual_seed(7);
    const UpdateStats sa = a->update(fx.batch, fx.w, fx.on, fx.sn, fx.td);
    torch::manual_seed(7);
    const UpdateStats sb = b->update(fx.batch, fx.w, fx.on, fx.sn, fx.td);
    EXPECT_EQ(sa.critic_loss, sb.critic_loss);
    EXPECT_TRUE(actor_params(*a) == actor_params(*b));
    // Another algorithm's (or COADM's) state is refused, naming both.
    const std::string other = algo == "qmix" ? "ma2d3qn" : algo == "ma2d3qn" ? "qmix" : algo == "matd3" ? "maddpg" : "matd3";
    auto c = make_learner(config(other), fx.L);
    try {
      c->load(bytes, "ckpt.bin");
      FAIL() << other << " loaded " << algo << "'s state";
    } catch (const UserError& e) {
      EXPECT_NE(std::string(e.what()).find(algo), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find("ckpt.bin"), std::string::npos) << e.what();
    }
    auto coadm = make_learner(config("coadm"), fx.L);
    EXPECT_THROW(coadm->load(bytes, "ckpt.bin"), UserError);
    EXPECT_THROW(a->load(coadm->save(), "coadm.bin"), UserError);
  }
  EXPECT_THROW(make_learner(config("dqn"), layout()), UserError);
}

TEST(Baselines, QmixFitsTheTeamRewardMa2d3qnEachUavsOwn) {
  // Zero discount: QMIX's Q_tot regresses on the team reward, MA2D3QN's Q_n on
  // each UAV's own. UAV 0 always earns +1, the others 0. MA2D3QN fits only if
  // its Q_n separate (Q_0 = 1, Q_1 = Q_2 = 0: mean 1/3, loss ~0; equal Q_n of
  // 1/3 would leave a loss of 0.22); QMIX fits the team reward's mean 1/3.
  SequenceLayout L = layout();
  Fixture fx(L, true, 16);
  for (int s = 0; s < 16; ++s) {
    for (int f = 0; f < L.frames(); ++f) {
      float* fr = fx.batch.data() + static_cast<size_t>(s) * L.size() + L.frame_begin(f);
      for (int i = 0; i < L.n; ++i) fr[L.reward_off() + static_cast<size_t>(i)] = i == 0 ? 1.0f : 0.0f;
    }
  }
  LearnerConfig cfg = config("ma2d3qn");
  cfg.gamma = 0.0;
  cfg.critic_lr = 3e-3;
  auto l = make_learner(cfg, L);
  UpdateStats s;
  for (int k = 0; k < 300; ++k) s = l->update(fx.batch, fx.w, fx.on, fx.sn, fx.td);
  EXPECT_LT(s.critic_loss, 0.05);
  // Mean chosen Q over the 3 UAVs ~ (1 + 0 + 0) / 3, and the exported
  // network separates them: UAV 0's values near 1, the others' near 0 (a
  // team-reward target would give all three 1/3).
  EXPECT_NEAR(s.q_mean, 1.0 / 3.0, 0.1);
  ActorModel m(l->actor_shape());
  l->export_actor(m);
  // Each UAV's Q at the action it took in the first loss frame, the GRU
  // warmed over the burn-in from the stored state (as the learner unrolls).
  double q0 = 0, q1 = 0;
  for (int s_item = 0; s_item < 16; ++s_item) {
    const float* item = fx.batch.data() + static_cast<size_t>(s_item) * L.size();
    std::vector<float> h(item, item + L.h0_size()), q(static_cast<size_t>(L.n * kDiscreteActions));
    for (int f = 0; f <= L.burn_in; ++f) {
      const float* fr = item + L.frame_begin(f);
      const std::vector<float> obs(fr + L.obs_off(), fr + L.obs_off() + static_cast<size_t>(L.n * L.obs_dim));
      m.q_values(obs, std::vector<int>{0, 1, 2}, h, q);
    }
    const float* fr = item + L.frame_begin(L.burn_in);
    auto taken = [&](int i) {
      const int k = nearest_discrete_action(std::span<const float>(fr + L.action_off() + static_cast<size_t>(i * 4), 4));
      return q[static_cast<size_t>(i * kDiscreteActions + k)];
    };
    q0 += taken(0) / 16.0;
    q1 += taken(1) / 16.0;
  }
  std::printf("MA2D3QN Q of the taken action, UAV 0: %.3f, UAV 1: %.3f\n", q0, q1);
  EXPECT_GT(q0, 0.7);
  EXPECT_LT(q1, 0.3);
  cfg.algo = "qmix";
  auto q = make_learner(cfg, L);
  for (int k = 0; k < 300; ++k) s = q->update(fx.batch, fx.w, fx.on, fx.sn, fx.td);
  EXPECT_LT(s.critic_loss, 0.05);  // Q_tot fits the team reward (mean over UAVs: 1/3)
}

}  // namespace coadm::rl
