// The learner: exported actor = torch actor, temperatures move toward the
// target entropy, a NaN batch is skipped and counted and never saved,
// learner state round-trips exactly, mismatched state is refused.
#include "rl/learn/learner.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <map>

#include "core/error.hpp"
#include "core/rng.hpp"
#include "rl/learn/torch_common.hpp"
#include "rl/nets/nets.hpp"
#include "support/learner_batch.hpp"

namespace coadm::rl {

namespace {

SequenceLayout layout(int obs_dim = 12) { return testing::small_layout(obs_dim); }
using Fixture = testing::LearnerBatch;
using testing::actor_params;

// Calls edit(frame, layout) on every frame of every item of the batch.
template <typename Edit>
void edit_frames(Fixture& fx, Edit edit) {
  const SequenceLayout& L = fx.L;
  const size_t items = fx.w.size();
  for (size_t s = 0; s < items; ++s) {
    for (int f = 0; f < L.frames(); ++f) edit(fx.batch.data() + s * L.size() + L.frame_begin(f), L);
  }
}

}  // namespace

// n-step targets by hand (gamma 0.5, 3 steps, a window of 4 loss frames):
// column 0 runs on, column 1 ends terminal after loss frame 1 (nothing
// bootstrapped), column 2 times out there (its final frame bootstraps).
TEST(Learner, NStepTargetsStopAtTerminalsTimeOutsAndTheWindow) {
  const torch::Tensor r = torch::tensor({1.f, 2.f, 3.f, 4.f}).view({4, 1}).repeat({1, 3});
  const torch::Tensor v = torch::tensor({10.f, 20.f, 30.f, 40.f}).view({4, 1}).repeat({1, 3});
  torch::Tensor not_term = torch::ones({4, 3}), next_ok = torch::ones({4, 3});
  not_term[1][1] = 0;
  next_ok[1][2] = 0;
  const torch::Tensor y = n_step_targets(r, v, not_term, next_ok, 0.5, 3);
  const std::vector<std::vector<float>> want = {{6.5f, 2.f, 7.f},   // 1 + 1 + 0.75 + 0.125 * 30; 1 + 1; 1 + 1 + 0.25 * 20
                                                {9.5f, 2.f, 12.f},  // 2 + 1.5 + 1 + 0.125 * 40; 2; 2 + 0.5 * 20
                                                {15.f, 15.f, 15.f}, // 3 + 2 + 0.25 * 40: the window ends
                                                {24.f, 24.f, 24.f}};
  for (int k = 0; k < 4; ++k) {
    for (int s = 0; s < 3; ++s) EXPECT_FLOAT_EQ(y[k][s].item<float>(), want[k][s]) << "k " << k << " s " << s;
  }
  // One step is the one-step target; per-UAV rewards (K, S, n) broadcast the
  // frame flags over the UAVs.
  EXPECT_TRUE(torch::equal(n_step_targets(r, v, not_term, next_ok, 0.5, 1), r + 0.5 * not_term * v));
  const torch::Tensor ya = n_step_targets(torch::stack({r, 2 * r}, 2), torch::stack({v, 2 * v}, 2), not_term,
                                          next_ok, 0.5, 3);
  EXPECT_TRUE(torch::allclose(ya.select(2, 0), y));
  EXPECT_TRUE(torch::allclose(ya.select(2, 1), 2 * y));
}

TEST(Learner, ExportedActorMatchesTheTorchActor) {
  const int od = 10, n = 3, H = 16;
  torch::manual_seed(1);
  Actor actor(od, n, H, 4);
  ActorModel m(ActorShape{od, n, H, 4});
  export_actor_weights(*actor, m);  // normalizer: identity (count 0)
  const int B = 6;
  torch::Tensor obs = torch::randn({B, od});
  torch::Tensor ids = torch::tensor({0, 1, 2, 0, 1, 2}, torch::kInt64);
  torch::Tensor h = torch::randn({B, H}) * 0.3;
  std::vector<float> o(obs.data_ptr<float>(), obs.data_ptr<float>() + obs.numel());
  std::vector<float> hv(h.data_ptr<float>(), h.data_ptr<float>() + h.numel()), mean(B * 4), ls(B * 4);
  std::vector<int> id = {0, 1, 2, 0, 1, 2};
  for (int step = 0; step < 3; ++step) {  // three recurrent steps
    const ActorOutput ref = actor->forward(obs, ids, h);
    m.forward(o, id, hv, mean, ls);
    h = ref.hidden.detach();
    for (int k = 0; k < B * H; ++k) ASSERT_NEAR(hv[static_cast<size_t>(k)], h.data_ptr<float>()[k], 1e-5);
    const torch::Tensor rm = ref.mean.detach().contiguous(), rl = ref.log_std.detach().contiguous();
    for (int k = 0; k < B * 4; ++k) {
      ASSERT_NEAR(mean[static_cast<size_t>(k)], rm.data_ptr<float>()[k], 1e-5);
      ASSERT_NEAR(ls[static_cast<size_t>(k)], rl.data_ptr<float>()[k], 1e-5);
    }
  }
}

TEST(Learner, TemperatureMovesTowardTheTargetEntropy) {
  Fixture fx(layout());
  for (double target : {-8.0, 20.0}) {
    LearnerConfig cfg;
    cfg.target_entropy = target;
    cfg.alpha_lr = 1e-2;
    CoadmLearner l(cfg, fx.L);
    const std::vector<double> a0 = l.alphas();
    double entropy = 0;
    for (int k = 0; k < 20; ++k) {
      const UpdateStats st = l.update(fx.batch, fx.w, fx.on, fx.sn, fx.td);
      ASSERT_FALSE(st.skipped);
      entropy = st.entropy;
    }
    const std::vector<double> a1 = l.alphas();
    ASSERT_EQ(a1.size(), 3u);
    // Entropy of the initial policy is about 2.6 nats per agent: above -8
    // (alpha falls), below 20 (alpha rises).
    ASSERT_GT(entropy, -8.0);
    ASSERT_LT(entropy, 20.0);
    for (size_t i = 0; i < a1.size(); ++i) {
      if (target < entropy) {
        EXPECT_LT(a1[i], a0[i] * 0.9) << "agent " << i;
      } else {
        EXPECT_GT(a1[i], a0[i] * 1.1) << "agent " << i;
      }
    }
  }
}

TEST(Learner, UpdatesChangeEveryNetworkAndReturnPriorities) {
  Fixture fx(layout());
  CoadmLearner l(LearnerConfig{}, fx.L);
  const std::vector<float> before = actor_params(l);
  const std::string s0 = l.save();
  const std::map<std::string, double> nets0 = l.module_checksums();
  const UpdateStats st = l.update(fx.batch, fx.w, fx.on, fx.sn, fx.td);
  // Every network moves: the actor, both utility critics, both mixers, and
  // their targets (soft updates).
  const std::map<std::string, double> nets1 = l.module_checksums();
  ASSERT_EQ(nets0.size(), 9u);
  for (const char* k : {"actor", "q1", "q2", "m1", "m2", "q1t", "q2t", "m1t", "m2t"}) {
    ASSERT_TRUE(nets1.count(k)) << k;
    EXPECT_NE(nets1.at(k), nets0.at(k)) << k << " did not move";
  }
  EXPECT_FALSE(st.skipped);
  EXPECT_TRUE(std::isfinite(st.critic_loss) && st.critic_loss > 0);
  EXPECT_EQ(l.updates(), 1u);
  EXPECT_TRUE(actor_params(l) != before);
  for (float t : fx.td) EXPECT_TRUE(std::isfinite(t) && t > 0);
  EXPECT_TRUE(l.save() != s0);
}

// The schedule's factor reaches every optimizer: at 0 an update moves no
// weight (Adam's step is proportional to the rate), at 1 it moves them all.
TEST(Learner, TheLearningRateFactorScalesEveryStep) {
  Fixture fx(layout());
  CoadmLearner l(LearnerConfig{}, fx.L);
  const std::vector<float> before = actor_params(l);
  const std::vector<double> alphas = l.alphas();
  UpdateOptions frozen;
  frozen.lr_scale = 0.0;
  // The checksum holds the target networks too, whose soft update rounds.
  const double sum = l.parameter_checksum(), tolerance = 1e-6 * std::abs(sum);
  EXPECT_FALSE(l.update(fx.batch, fx.w, fx.on, fx.sn, fx.td, frozen).skipped);
  EXPECT_TRUE(actor_params(l) == before);
  EXPECT_NEAR(l.parameter_checksum(), sum, tolerance);
  EXPECT_EQ(l.alphas(), alphas);
  EXPECT_FALSE(l.update(fx.batch, fx.w, fx.on, fx.sn, fx.td).skipped);
  EXPECT_TRUE(actor_params(l) != before);
  EXPECT_GT(std::abs(l.parameter_checksum() - sum), 10 * tolerance);
  EXPECT_NE(l.alphas(), alphas);
}

TEST(Learner, NanLossIsSkippedCountedAndNeverSaved) {
  Fixture fx(layout());
  CoadmLearner l(LearnerConfig{}, fx.L);
  l.update(fx.batch, fx.w, fx.on, fx.sn, fx.td);
  const std::vector<float> before = actor_params(l);
  const std::string saved = l.save();
  std::vector<float> td_before = fx.td;
  l.inject_nan_for_test();
  const UpdateStats st = l.update(fx.batch, fx.w, fx.on, fx.sn, fx.td);
  EXPECT_TRUE(st.skipped);
  EXPECT_EQ(l.skipped(), 1u);
  EXPECT_EQ(l.updates(), 1u);
  EXPECT_TRUE(actor_params(l) == before);
  EXPECT_TRUE(fx.td == td_before);
  // Nothing of the bad batch reaches the saved state: it equals the one before
  // except for the skip counter.
  CoadmLearner a(LearnerConfig{}, fx.L), b(LearnerConfig{}, fx.L);
  a.load(saved, "before");
  b.load(l.save(), "after");
  EXPECT_TRUE(actor_params(a) == actor_params(b));
  EXPECT_EQ(b.skipped(), 1u);
  for (double x : b.alphas()) EXPECT_TRUE(std::isfinite(x));
  // A non-finite input (the other way a batch goes bad) is caught the same way.
  std::vector<float> bad = fx.batch;
  bad[fx.L.frame_begin(fx.L.burn_in) + fx.L.reward_off()] = std::numeric_limits<float>::infinity();
  EXPECT_TRUE(l.update(bad, fx.w, fx.on, fx.sn, fx.td).skipped);
  EXPECT_EQ(l.skipped(), 2u);
  EXPECT_TRUE(actor_params(l) == before);
}

TEST(Learner, ANonFiniteActorLossStepsNothing) {
  // Every loss is checked before anything is stepped: a bad actor loss must
  // leave the critics, mixers, targets and temperatures as they were too.
  Fixture fx(layout());
  CoadmLearner l(LearnerConfig{}, fx.L);
  l.update(fx.batch, fx.w, fx.on, fx.sn, fx.td);
  const double before = l.parameter_checksum();
  const std::string saved = l.save();
  l.inject_nan_for_test(/*actor=*/true);
  EXPECT_TRUE(l.update(fx.batch, fx.w, fx.on, fx.sn, fx.td).skipped);
  EXPECT_EQ(l.parameter_checksum(), before);
  l.inject_nan_for_test(/*actor=*/false);
  EXPECT_TRUE(l.update(fx.batch, fx.w, fx.on, fx.sn, fx.td).skipped);
  EXPECT_EQ(l.parameter_checksum(), before);
  EXPECT_EQ(l.skipped(), 2u);
  // The checksum sees a real update.
  EXPECT_FALSE(l.update(fx.batch, fx.w, fx.on, fx.sn, fx.td).skipped);
  EXPECT_NE(l.parameter_checksum(), before);
}

TEST(Learner, BehaviourCloningPullsTheActorToTheExpertsActions) {
  SequenceLayout L = layout();
  L.expert = true;
  Fixture fx(L);
  // The expert always commands (0.5, -0.5, 0.25, 0) for every flying UAV.
  const float want[4] = {0.5f, -0.5f, 0.25f, 0.0f};
  for (int s = 0; s < 8; ++s) {
    for (int f = 0; f < L.frames(); ++f) {
      float* fr = fx.batch.data() + static_cast<size_t>(s) * L.size() + L.frame_begin(f);
      for (int i = 0; i < L.n; ++i) {
        for (int a = 0; a < 4; ++a) fr[L.expert_off() + static_cast<size_t>(i * 4 + a)] = want[a];
      }
    }
  }
  LearnerConfig cfg;
  cfg.actor_lr = 3e-3;
  CoadmLearner l(cfg, L);
  UpdateOptions warm;
  warm.bc_weight = 1.0;
  warm.bc_only = true;
  const double first = l.update(fx.batch, fx.w, fx.on, fx.sn, fx.td, warm).bc_loss;
  double last = first;
  for (int k = 0; k < 150; ++k) last = l.update(fx.batch, fx.w, fx.on, fx.sn, fx.td, warm).bc_loss;
  EXPECT_GT(first, 0.05);
  EXPECT_LT(last, 0.1 * first);
  // Without the warm start the SAC term joins in and the BC term still holds.
  UpdateOptions joint;
  joint.bc_weight = 1.0;
  const UpdateStats st = l.update(fx.batch, fx.w, fx.on, fx.sn, fx.td, joint);
  EXPECT_FALSE(st.skipped);
  EXPECT_LT(st.bc_loss, 0.2 * first);
}

TEST(Learner, TeamRewardSumsOrAveragesTheUavsRewardsPlusTheSwarmTerm) {
  // gamma = 0: Q_tot regresses onto r_tot itself; every UAV gets reward 1 and
  // the swarm-level term of every decision is `team`.
  auto fitted_q = [](bool sum, float team = 0.0f) {
    SequenceLayout L = layout();
    Fixture fx(L);
    edit_frames(fx, [&](float* fr, const SequenceLayout& l) {
      for (int i = 0; i < l.n; ++i) fr[l.reward_off() + static_cast<size_t>(i)] = 1.0f;
      fr[l.team_off()] = team;
    });
    LearnerConfig cfg;
    cfg.gamma = 0.0;
    cfg.critic_lr = 3e-3;
    cfg.team_sum = sum;
    CoadmLearner l(cfg, L);
    double q = 0;
    for (int k = 0; k < 300; ++k) q = l.update(fx.batch, fx.w, fx.on, fx.sn, fx.td).q_mean;
    return q;
  };
  EXPECT_NEAR(fitted_q(false), 1.0, 0.15);
  EXPECT_NEAR(fitted_q(true), 3.0, 0.3);  // n = 3 UAVs
  EXPECT_NEAR(fitted_q(false, -0.5f), 0.5, 0.15);
  EXPECT_NEAR(fitted_q(true, 1.0f), 4.0, 0.4);
}

TEST(Learner, EntropiesAggregateOverTheUavsAsTheRewardsDo) {
  // No reward at all: the soft values hold only the entropy bonus,
  // Q_tot = gamma (Q_tot' - w_e sum_n alpha_n log pi_n), so the fitted Q_tot
  // is w_e gamma / (1 - gamma) sum_n alpha_n H_n. A team reward summed over
  // the 3 UAVs sums their entropies (w_e = 1); a mean one averages them
  // (w_e = 1/3), so each UAV's entropy weighs against its own share of Q_tot.
  auto fitted_q = [](bool sum) {
    SequenceLayout L = layout();
    Fixture fx(L);
    edit_frames(fx, [](float* fr, const SequenceLayout& l) {
      for (int i = 0; i < l.n; ++i) fr[l.reward_off() + static_cast<size_t>(i)] = 0.0f;
      fr[l.terminal_off()] = 0.0f;
    });
    LearnerConfig cfg;
    cfg.gamma = 0.5;
    cfg.tau = 0.05;
    cfg.critic_lr = 3e-3;
    cfg.actor_lr = 1e-7;  // keep the entropies where they are
    cfg.alpha_lr = 1e-7;
    cfg.team_sum = sum;
    CoadmLearner l(cfg, L);
    UpdateStats st;
    for (int k = 0; k < 400; ++k) st = l.update(fx.batch, fx.w, fx.on, fx.sn, fx.td);
    EXPECT_FALSE(st.skipped);
    // The fixed point: gamma / (1 - gamma) = 1 times w_e n alpha H.
    const double expected = (sum ? 3.0 : 1.0) * st.alpha_mean * st.entropy;
    EXPECT_NEAR(st.q_mean, expected, 0.25 * std::abs(expected) + 0.05) << (sum ? "sum" : "mean");
    return st.q_mean;
  };
  // Summed entropies would make the two equal (or the mean one 3 times too large).
  const double q_mean = fitted_q(false), q_sum = fitted_q(true);
  EXPECT_GT(q_sum / q_mean, 2.0);
}

TEST(Learner, CreditAllocationSplitsTheSwarmSurplus) {
  // The UAVs' own rewards sum to less than the team reward by the swarm term
  // t of every decision: with rho > 1 the allocation hands out exactly that
  // surplus, sum_n |r_n - R_n| = |t| per decision (rl/credit/credit.hpp), so
  // the logged spread (mean over UAV decisions) is |t| / n. Without a surplus
  // there is nothing to split (r = R). A learner that ignored the team term
  // or an allocation that returned the local rewards would log 0 here.
  SequenceLayout L = layout();
  auto spread = [&](float team) {
    Fixture fx(L);
    edit_frames(fx, [&](float* fr, const SequenceLayout& l) {
      for (int i = 0; i < l.n; ++i) fr[l.reward_off() + static_cast<size_t>(i)] = 0.5f * static_cast<float>(i + 1);
      fr[l.team_off()] = team;
    });
    LearnerConfig cfg;
    cfg.credit_weight = 1.0;
    cfg.credit_rho = 2.0;
    cfg.team_sum = true;
    CoadmLearner l(cfg, L);
    const UpdateStats st = l.update(fx.batch, fx.w, fx.on, fx.sn, fx.td);
    EXPECT_FALSE(st.skipped);
    EXPECT_NEAR(st.credit_local, (0.5 + 1.0 + 1.5) / 3.0, 1e-5);  // mean |R_n|
    EXPECT_NEAR(st.team_reward, team, 1e-6);
    return st.credit_spread;
  };
  EXPECT_NEAR(spread(0.0f), 0.0, 1e-5);
  EXPECT_NEAR(spread(-0.6f), 0.6 / 3.0, 1e-4);
  EXPECT_NEAR(spread(1.5f), 1.5 / 3.0, 1e-4);
}

TEST(Learner, LocalCreditLossFitsEachUtilityToItsAllocatedReward) {
  // gamma = 0 and UAV 0 earns -1 while the others earn +1: the global loss
  // alone cannot tell the utilities apart, the local credit loss fits each
  // Q_n to its own allocated reward r_n (= R_n here: rho > 1, sum R_n = r_tot).
  SequenceLayout L = layout();
  Fixture fx(L);
  edit_frames(fx, [](float* fr, const SequenceLayout& l) {
    for (int i = 0; i < l.n; ++i) fr[l.reward_off() + static_cast<size_t>(i)] = i == 0 ? -1.0f : 1.0f;
  });
  LearnerConfig cfg;
  cfg.gamma = 0.0;
  cfg.critic_lr = 3e-3;
  cfg.team_sum = true;
  CoadmLearner off(cfg, L);
  EXPECT_EQ(off.update(fx.batch, fx.w, fx.on, fx.sn, fx.td).local_loss, 0.0);
  cfg.credit_weight = 1.0;
  CoadmLearner l(cfg, L);
  const UpdateStats first = l.update(fx.batch, fx.w, fx.on, fx.sn, fx.td);
  EXPECT_GT(first.local_loss, 0.5);
  EXPECT_NEAR(first.credit_spread, 0.0, 1e-5);
  UpdateStats last = first;
  for (int k = 0; k < 600; ++k) last = l.update(fx.batch, fx.w, fx.on, fx.sn, fx.td);
  EXPECT_FALSE(last.skipped);
  EXPECT_LT(last.local_loss, 0.3 * first.local_loss);
}

TEST(Learner, StateRoundTripsAndMismatchIsRefused) {
  Fixture fx(layout());
  CoadmLearner a(LearnerConfig{}, fx.L);
  for (int k = 0; k < 3; ++k) a.update(fx.batch, fx.w, fx.on, fx.sn, fx.td);
  const std::string bytes = a.save();
  CoadmLearner b(LearnerConfig{}, fx.L);
  b.load(bytes, "ckpt");
  EXPECT_TRUE(actor_params(a) == actor_params(b));
  EXPECT_EQ(a.alphas(), b.alphas());
  EXPECT_EQ(b.updates(), 3u);
  // Targets, optimizer moments and temperatures came along: the next update
  // (same sampling noise) is identical on both.
  torch::manual_seed(7);
  const UpdateStats sa = a.update(fx.batch, fx.w, fx.on, fx.sn, fx.td);
  torch::manual_seed(7);
  const UpdateStats sb = b.update(fx.batch, fx.w, fx.on, fx.sn, fx.td);
  EXPECT_EQ(sa.critic_loss, sb.critic_loss);
  EXPECT_EQ(sa.actor_loss, sb.actor_loss);
  EXPECT_TRUE(actor_params(a) == actor_params(b));
  EXPECT_EQ(a.alphas(), b.alphas());
  CoadmLearner other(LearnerConfig{}, layout(13));
  try {
    other.load(bytes, "ckpt.bin");
    FAIL() << "a learner with another observation size loaded the state";
  } catch (const UserError& e) {
    EXPECT_NE(std::string(e.what()).find("ckpt.bin"), std::string::npos) << e.what();
  }
  EXPECT_THROW(b.load("garbage", "junk.bin"), UserError);
}

}  // namespace coadm::rl
