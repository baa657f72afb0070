// Sequence building (burn-in, overlap, padding, bootstrap frames, danger flag,
// routing key) and the in-process transport.
#include "rl/sequence.hpp"

#include <gtest/gtest.h>

#include <chrono>
#include <thread>

#include "edgecloud/transport.hpp"

namespace coadm::rl {

using edgecloud::ExperienceChunk;  // the in-process transport test below
using edgecloud::InProcessTransport;

namespace {

SequenceLayout small_layout() {
  SequenceLayout L;
  L.n = 2;
  L.obs_dim = 5;
  L.state_dim = 3;
  L.hidden = 2;
  L.burn_in = 2;
  L.length = 3;
  L.ray_offset = 3;
  L.rays = 2;
  return L;
}

// Feeds decision d of an episode: obs[0] = d (UAV 0) and d + 0.5 (UAV 1),
// hidden = d, action = d / 100, reward = d.
void feed(SequenceBuilder& b, const SequenceLayout& L, int d, SequenceItems& out) {
  std::vector<float> obs(static_cast<size_t>(L.n * L.obs_dim), 1.0f), state(static_cast<size_t>(L.state_dim), static_cast<float>(d)),
      alive(static_cast<size_t>(L.n), 1.0f), hidden(L.h0_size(), static_cast<float>(d)),
      action(static_cast<size_t>(L.n * L.action_dim), static_cast<float>(d) / 100.0f);
  obs[0] = static_cast<float>(d);
  obs[static_cast<size_t>(L.obs_dim)] = static_cast<float>(d) + 0.5f;
  b.add_decision(obs, state, alive, hidden, action, out);
}

void outcome(SequenceBuilder& b, const SequenceLayout& L, int d, bool terminal, bool end,
             SequenceItems& out, bool danger = false) {
  std::vector<float> reward(static_cast<size_t>(L.n), static_cast<float>(d));
  std::vector<uint8_t> dg(static_cast<size_t>(L.n), danger ? 1 : 0);
  std::vector<float> fo(static_cast<size_t>(L.n * L.obs_dim), 1.0f), fs(static_cast<size_t>(L.state_dim), -1.0f),
      fa(static_cast<size_t>(L.n), 0.0f);
  fo[0] = 1000.0f;  // marks the final observation
  b.add_outcome(reward, 0.0f, dg, terminal, end, fo, fs, fa, out);
}

float frame_value(const SequenceLayout& L, const SequenceItems& it, size_t item, int f, size_t off) {
  return it.payload[item * L.size() + L.frame_begin(f) + off];
}

}  // namespace

TEST(Sequence, EveryDecisionIsALossFrameExactlyOnce) {
  const SequenceLayout L = small_layout();
  SequenceBuilder b(L);
  SequenceItems out;
  const int decisions = 10;
  for (int d = 0; d < decisions; ++d) {
    feed(b, L, d, out);
    outcome(b, L, d, false, d == decisions - 1, out);
  }
  // 10 decisions, 3 loss frames per item: items with 3, 3, 3, 1.
  ASSERT_EQ(out.count, 4u);
  EXPECT_EQ(out.loss_frames, decisions);
  std::vector<int> seen(decisions, 0);
  for (size_t s = 0; s < out.count; ++s) {
    for (int f = L.burn_in; f < L.burn_in + L.length; ++f) {
      if (frame_value(L, out, s, f, L.step_ok_off()) == 0.0f) continue;
      const int d = static_cast<int>(frame_value(L, out, s, f, L.obs_off()));
      ASSERT_GE(d, 0);
      ASSERT_LT(d, decisions);
      ++seen[static_cast<size_t>(d)];
      // The next frame is the following decision (or the final observation).
      const float next = frame_value(L, out, s, f + 1, L.obs_off());
      EXPECT_EQ(next, d + 1 == decisions ? 1000.0f : static_cast<float>(d + 1));
      EXPECT_EQ(frame_value(L, out, s, f, L.reward_off()), static_cast<float>(d));
      EXPECT_EQ(frame_value(L, out, s, f, L.obs_off() + static_cast<size_t>(L.obs_dim)), d + 0.5f);
    }
  }
  for (int d = 0; d < decisions; ++d) EXPECT_EQ(seen[static_cast<size_t>(d)], 1) << "decision " << d;
}

TEST(Sequence, FirstItemIsFrontPaddedAndLaterItemsCarryBurnIn) {
  const SequenceLayout L = small_layout();
  SequenceBuilder b(L);
  SequenceItems out;
  for (int d = 0; d < 7; ++d) {
    feed(b, L, d, out);
    outcome(b, L, d, false, false, out);
  }
  ASSERT_EQ(out.count, 2u);
  // Item 0: two padding frames, zero GRU state, loss frames 0..2, bootstrap 3.
  for (int f = 0; f < L.burn_in; ++f) EXPECT_EQ(frame_value(L, out, 0, f, L.frame_ok_off()), 0.0f);
  for (size_t k = 0; k < L.h0_size(); ++k) EXPECT_EQ(out.payload[k], 0.0f);
  EXPECT_EQ(frame_value(L, out, 0, L.burn_in, L.obs_off()), 0.0f);
  EXPECT_EQ(frame_value(L, out, 0, L.frames() - 1, L.obs_off()), 3.0f);
  EXPECT_EQ(frame_value(L, out, 0, L.frames() - 1, L.step_ok_off()), 0.0f);
  // Item 1 starts at decision 1 (burn-in 1, 2), loss frames 3..5, GRU state
  // stored from before decision 1.
  EXPECT_EQ(frame_value(L, out, 1, 0, L.obs_off()), 1.0f);
  EXPECT_EQ(frame_value(L, out, 1, 0, L.frame_ok_off()), 1.0f);
  EXPECT_EQ(out.payload[L.size()], 1.0f);
  EXPECT_EQ(frame_value(L, out, 1, L.burn_in, L.obs_off()), 3.0f);
}

TEST(Sequence, TerminalAndTimeoutDifferAndTailIsPadded) {
  const SequenceLayout L = small_layout();
  for (bool terminal : {true, false}) {
    SequenceBuilder b(L);
    SequenceItems out;
    for (int d = 0; d < 2; ++d) {
      feed(b, L, d, out);
      outcome(b, L, d, terminal && d == 1, d == 1, out);
    }
    ASSERT_EQ(out.count, 1u);
    const int last = L.burn_in + 1;  // loss frame of decision 1
    EXPECT_EQ(frame_value(L, out, 0, last, L.terminal_off()), terminal ? 1.0f : 0.0f);
    EXPECT_EQ(frame_value(L, out, 0, last, L.step_ok_off()), 1.0f);
    // Final frame: final observation and state, nobody alive.
    EXPECT_EQ(frame_value(L, out, 0, last + 1, L.obs_off()), 1000.0f);
    EXPECT_EQ(frame_value(L, out, 0, last + 1, L.state_off()), -1.0f);
    EXPECT_EQ(frame_value(L, out, 0, last + 1, L.alive_off()), 0.0f);
    EXPECT_EQ(frame_value(L, out, 0, last + 1, L.step_ok_off()), 0.0f);
    // Back padding after it.
    for (int f = last + 2; f < L.frames(); ++f) EXPECT_EQ(frame_value(L, out, 0, f, L.frame_ok_off()), 0.0f);
    // The next episode starts clean.
    feed(b, L, 0, out);
    outcome(b, L, 0, false, true, out);
    EXPECT_EQ(out.count, 2u);
    EXPECT_EQ(frame_value(L, out, 1, 0, L.frame_ok_off()), 0.0f);
  }
}

TEST(Sequence, DangerFlagAndKeyComeFromLossFrames) {
  const SequenceLayout L = small_layout();
  SequenceBuilder b(L);
  SequenceItems out;
  for (int d = 0; d < 3; ++d) {
    feed(b, L, d, out);
    outcome(b, L, d, false, d == 2, out, /*danger=*/d == 1);
  }
  ASSERT_EQ(out.count, 1u);
  EXPECT_EQ(out.danger[0], 1);
  // Rays are the observation's entries 3 and 4 (all 1 = nothing in range): closeness 0.
  ASSERT_EQ(out.keys.size(), L.key_dim());
  for (float k : out.keys) EXPECT_EQ(k, 0.0f);
  SequenceBuilder safe(L);
  SequenceItems out2;
  feed(safe, L, 0, out2);
  outcome(safe, L, 0, false, true, out2);
  EXPECT_EQ(out2.danger[0], 0);
}

TEST(Transport, BackpressureCloseAndLatestPolicy) {
  InProcessTransport t(2);
  EXPECT_FALSE(t.latest(0).has_value());
  t.publish({3, "abc"});
  ASSERT_TRUE(t.latest(0).has_value());
  EXPECT_EQ(t.latest(0)->version, 3u);
  EXPECT_FALSE(t.latest(3).has_value());  // nothing newer than what the edge has
  ASSERT_TRUE(t.push(ExperienceChunk{}));
  ASSERT_TRUE(t.push(ExperienceChunk{}));
  // The queue is full: a third push blocks until something is popped.
  std::atomic<bool> pushed{false};
  std::thread producer([&] {
    ExperienceChunk c;
    c.env_steps = 7;
    t.push(std::move(c));
    pushed = true;
  });
  std::this_thread::sleep_for(std::chrono::milliseconds(50));
  EXPECT_FALSE(pushed.load());
  ASSERT_TRUE(t.pop(std::chrono::milliseconds(10)).has_value());
  producer.join();
  EXPECT_TRUE(pushed.load());
  EXPECT_EQ(t.queued(), 2u);
  t.close();
  EXPECT_FALSE(t.push(ExperienceChunk{}));
  // What was queued is still drained after close, then pop returns nothing.
  EXPECT_TRUE(t.pop(std::chrono::milliseconds(1)).has_value());
  EXPECT_EQ(t.pop(std::chrono::milliseconds(1))->env_steps, 7);
  EXPECT_FALSE(t.pop(std::chrono::milliseconds(1)).has_value());
}

}  // namespace coadm::rl
