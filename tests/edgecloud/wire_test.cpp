// The distributed protocol's messages: round trips of every message, and the
// cloud's validation, one test per refusal reason (each would otherwise let
// the message through: the same message without the defect is accepted).
// Also the broker address, password files and the loopback rule.
#include "edgecloud/wire.hpp"

#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>

#include "edgecloud/redis.hpp"
#include "support/edgecloud_messages.hpp"
#include "support/rl_items.hpp"
#include "wire.pb.h"

namespace coadm::edgecloud {

namespace {

using testing::kItem;
using testing::kKey;
using testing::kNodes;
using testing::sample_chunk;

ExperienceShape shape() { return ExperienceShape{"run-a", kItem, kKey, kNodes}; }

bool any_edge(const std::string&) { return true; }

Decoded decode(const std::string& bytes) { return decode_experience(bytes, shape(), any_edge); }

Refusal refusal_of(const Decoded& d) {
  EXPECT_TRUE(std::holds_alternative<Refused>(d));
  return std::holds_alternative<Refused>(d) ? std::get<Refused>(d).reason : Refusal::kMalformed;
}

// The encoded sample with one field changed through the generated message.
template <class F>
std::string mutated(F&& change) {
  wire::Experience m;
  EXPECT_TRUE(m.ParseFromString(encode_experience(sample_chunk(), "run-a", 1)));
  change(m);
  return m.SerializeAsString();
}

}  // namespace

TEST(Wire, ExperienceRoundTripsEveryField) {
  const edgecloud::ExperienceChunk a = sample_chunk();
  const Decoded d = decode(encode_experience(a, "run-a", 7));
  ASSERT_TRUE(std::holds_alternative<edgecloud::ExperienceChunk>(d));
  const edgecloud::ExperienceChunk& b = std::get<edgecloud::ExperienceChunk>(d);
  EXPECT_EQ(b.edge, a.edge);
  EXPECT_EQ(b.policy_version, a.policy_version);
  EXPECT_EQ(b.env_steps, a.env_steps);
  EXPECT_EQ(b.uav_decisions, a.uav_decisions);
  EXPECT_EQ(b.items.count, a.items.count);
  EXPECT_EQ(b.items.payload, a.items.payload);
  EXPECT_EQ(b.items.keys, a.items.keys);
  EXPECT_EQ(b.items.danger, a.items.danger);
  EXPECT_EQ(b.items.loss_frames, a.items.loss_frames);
  ASSERT_EQ(b.episodes.size(), 2u);
  EXPECT_EQ(b.episodes[0].scenario_seed, 77u);
  EXPECT_EQ(b.episodes[0].end, sim::EpisodeEnd::kCrash);
  EXPECT_EQ(b.episodes[0].return_mean, -3.25);
  EXPECT_EQ(b.episodes[0].crashes, a.episodes[0].crashes);
  EXPECT_EQ(b.by_expert, a.by_expert);
  ASSERT_EQ(b.graph_segments.size(), 1u);
  EXPECT_EQ(b.graph_segments[0].first, 1);
  ASSERT_EQ(b.graph_segments[0].frames.size(), 2u);
  const auto& fa = a.graph_segments[0].frames[1];
  const auto& fb = b.graph_segments[0].frames[1];
  EXPECT_EQ(fb.x, fa.x);
  EXPECT_EQ(fb.mask, fa.mask);
  EXPECT_EQ(fb.adj, fa.adj);
  EXPECT_EQ(fb.ids, fa.ids);
  EXPECT_EQ(fb.pos, fa.pos);
  EXPECT_EQ(fb.vel, fa.vel);
  EXPECT_EQ(fb.time_s, fa.time_s);
  EXPECT_EQ(b.dropped_messages, 5);
}

TEST(Wire, RefusesOversizedMessages) {
  const std::string big(kMaxMessageBytes + 1, '\0');
  EXPECT_EQ(refusal_of(decode(big)), Refusal::kOversized);
}

TEST(Wire, RefusesMalformedProtobuf) {
  std::string bytes = encode_experience(sample_chunk(), "run-a", 1);
  EXPECT_EQ(refusal_of(decode(bytes.substr(0, bytes.size() / 2))), Refusal::kMalformed);
  EXPECT_EQ(refusal_of(decode(std::string("\xff\xff\xff\xff garbage", 12))), Refusal::kMalformed);
}

TEST(Wire, RefusesAnotherProtocolVersion) {
  EXPECT_EQ(refusal_of(decode(mutated([](wire::Experience& m) { m.set_protocol(kProtocolVersion + 1); }))),
            Refusal::kProtocol);
  EXPECT_EQ(refusal_of(decode(mutated([](wire::Experience& m) { m.clear_protocol(); }))), Refusal::kProtocol);
}

TEST(Wire, RefusesAnotherRun) {
  EXPECT_EQ(refusal_of(decode(encode_experience(sample_chunk(), "run-b", 1))), Refusal::kRun);
}

TEST(Wire, RefusesUnknownEdges) {
  const std::string bytes = encode_experience(sample_chunk(), "run-a", 1);
  auto only_edge2 = [](const std::string& e) { return e == "edge-2"; };
  EXPECT_EQ(refusal_of(decode_experience(bytes, shape(), only_edge2)), Refusal::kEdge);
  EXPECT_EQ(refusal_of(decode(mutated([](wire::Experience& m) { m.clear_edge(); }))), Refusal::kEdge);
}

TEST(Wire, RefusesEdgeIdsThatLogsCannotHoldBeforeAskingTheBroker) {
  // Even with every id known to the broker (a forged registration), ids
  // that would forge CSV rows or grow the logs are refused by their form.
  for (const std::string& bad : {std::string("a,b"), std::string("edge\nrow,1,2"), std::string(65, 'x'),
                                std::string(1 << 20, 'e'), std::string("sp ace"), std::string("a/b")}) {
    bool asked = false;
    const Decoded d = decode_experience(mutated([&](wire::Experience& m) { m.set_edge(bad); }), shape(),
                                        [&](const std::string&) { return asked = true; });
    ASSERT_EQ(refusal_of(d), Refusal::kEdge) << bad.substr(0, 20);
    EXPECT_FALSE(asked);
    EXPECT_LE(std::get<Refused>(d).detail.size(), 200u);  // a 1 MB id is not copied into the log
  }
  EXPECT_TRUE(valid_edge_id("host-1.lab_2"));
  EXPECT_TRUE(valid_edge_id(std::string(64, 'a')));
  EXPECT_FALSE(valid_edge_id(""));
  EdgeStatus st;
  st.edge = "a,b";
  EXPECT_THROW(decode_status(encode_status(st)), UserError);
  st.edge = "edge-1";
  EXPECT_EQ(decode_status(encode_status(st)).edge, "edge-1");
}

TEST(Wire, RefusesWrongShapes) {
  auto shape_refused = [](auto change) { return refusal_of(decode(mutated(change))) == Refusal::kShape; };
  EXPECT_TRUE(shape_refused([](wire::Experience& m) { m.set_item_size(kItem + 1); }));
  EXPECT_TRUE(shape_refused([](wire::Experience& m) { m.set_key_dim(kKey + 1); }));
  EXPECT_TRUE(shape_refused([](wire::Experience& m) { m.add_payload(1.0f); }));
  EXPECT_TRUE(shape_refused([](wire::Experience& m) { m.mutable_keys()->RemoveLast(); }));
  EXPECT_TRUE(shape_refused([](wire::Experience& m) { m.set_item_count(4); }));
  EXPECT_TRUE(shape_refused([](wire::Experience& m) { m.set_danger("\x01"); }));
  EXPECT_TRUE(shape_refused([](wire::Experience& m) { m.set_env_steps(-1); }));
  EXPECT_TRUE(shape_refused([](wire::Experience& m) { m.mutable_episodes(0)->add_crashes(0); }));
  EXPECT_TRUE(shape_refused([](wire::Experience& m) { m.mutable_episodes(0)->set_end(99); }));
  EXPECT_TRUE(shape_refused([](wire::Experience& m) { m.mutable_graph_segments(0)->mutable_frames(0)->add_mask(1); }));
  EXPECT_TRUE(shape_refused([](wire::Experience& m) { m.mutable_graph_segments(0)->set_first(5); }));
  // A run without the prediction network takes no graph frames.
  const std::string bytes = encode_experience(sample_chunk(), "run-a", 1);
  ExperienceShape no_graphs = shape();
  no_graphs.graph_nodes = 0;
  EXPECT_EQ(refusal_of(decode_experience(bytes, no_graphs, any_edge)), Refusal::kShape);
  EXPECT_TRUE(std::holds_alternative<edgecloud::ExperienceChunk>(
      decode_experience(encode_experience(sample_chunk(false), "run-a", 1), no_graphs, any_edge)));
}

TEST(Wire, RefusesCountsOutOfBounds) {
  ExperienceShape bounded = shape();
  bounded.n_uav = 3;
  bounded.length = 8;
  bounded.max_env_steps = 1000;
  auto refused = [&](auto change) {
    return refusal_of(decode_experience(mutated(change), bounded, any_edge)) == Refusal::kShape;
  };
  EXPECT_TRUE(std::holds_alternative<edgecloud::ExperienceChunk>(
      decode_experience(encode_experience(sample_chunk(), "run-a", 1), bounded, any_edge)));
  EXPECT_TRUE(refused([](wire::Experience& m) { m.set_env_steps(1001); }));  // would end or overflow the budget
  EXPECT_TRUE(refused([](wire::Experience& m) { m.set_loss_frames(25); }));  // 3 items x 8
  EXPECT_TRUE(refused([](wire::Experience& m) { m.set_uav_decisions(97); }));  // 32 x 3
  EXPECT_TRUE(refused([](wire::Experience& m) { m.set_dropped_messages(-1); }));
  EXPECT_TRUE(refused([](wire::Experience& m) { m.mutable_episodes(0)->set_uavs_crashed(2); }));  // 2 + 2 > 3
  EXPECT_TRUE(refused([](wire::Experience& m) { m.mutable_episodes(0)->set_numerical_failures(-1); }));
  EXPECT_TRUE(refused([](wire::Experience& m) { m.mutable_episodes(0)->set_crashes(1, 4); }));
  EXPECT_TRUE(refused([](wire::Experience& m) {
    m.set_env_steps(1);
    m.set_uav_decisions(1);
  }));  // two episodes cannot end in one world decision
}

TEST(Wire, RefusesNonFiniteValues) {
  const float nan = std::numeric_limits<float>::quiet_NaN(), inf = std::numeric_limits<float>::infinity();
  auto non_finite = [](auto change) { return refusal_of(decode(mutated(change))) == Refusal::kNonFinite; };
  EXPECT_TRUE(non_finite([&](wire::Experience& m) { m.set_payload(4, nan); }));
  EXPECT_TRUE(non_finite([&](wire::Experience& m) { m.set_keys(0, -inf); }));
  EXPECT_TRUE(non_finite([&](wire::Experience& m) { m.mutable_episodes(1)->set_return_mean(inf); }));
  EXPECT_TRUE(non_finite([&](wire::Experience& m) { m.mutable_graph_segments(0)->mutable_frames(1)->set_x(3, nan); }));
  EXPECT_TRUE(non_finite([&](wire::Experience& m) { m.mutable_graph_segments(0)->mutable_frames(0)->set_pos(2, inf); }));
}

namespace {

// A run's item layout small enough to write values by hand: 3 UAVs,
// frames 0-1 burn-in, 2-4 loss frames, 5 the bootstrap.
rl::SequenceLayout small_layout() {
  rl::SequenceLayout L;
  L.n = 3;
  L.obs_dim = 5;
  L.state_dim = 4;
  L.hidden = 6;
  L.burn_in = 2;
  L.length = 3;
  return L;
}

// The sample chunk with two well-formed items of layout L (recurrent state in [-1, 1]).
edgecloud::ExperienceChunk chunk_of_two_items(const rl::SequenceLayout& L) {
  edgecloud::ExperienceChunk c = sample_chunk(false);
  c.items.count = 2;
  c.items.payload = testing::well_formed_items(L, 2, 7, 0.3, true);
  for (size_t i = 0; i < 2; ++i) {
    float* item = c.items.payload.data() + i * L.size();
    for (size_t k = 0; k < L.h0_size(); ++k) item[k] = std::tanh(item[k]);
  }
  return c;
}

}  // namespace

TEST(Wire, RefusesFiniteButAbsurdValuesByTheirRange) {
  // Generic bounds, with or without a layout.
  auto range = [](auto change) { return refusal_of(decode(mutated(change))) == Refusal::kRange; };
  EXPECT_TRUE(range([](wire::Experience& m) { m.set_keys(0, 1e30f); }));
  EXPECT_TRUE(range([](wire::Experience& m) { m.set_payload(3, 1e30f); }));
  EXPECT_TRUE(range([](wire::Experience& m) { m.mutable_episodes(0)->set_time_s(-1.0); }));
  EXPECT_TRUE(range([](wire::Experience& m) { m.mutable_episodes(1)->set_return_mean(1e30); }));
  EXPECT_TRUE(range([](wire::Experience& m) { m.mutable_graph_segments(0)->mutable_frames(0)->set_pos(1, 1e30); }));
  EXPECT_TRUE(range([](wire::Experience& m) { m.mutable_graph_segments(0)->mutable_frames(1)->set_mask(0, 7.0f); }));

  // With the run's layout every field of every item has its own range.
  const rl::SequenceLayout L = small_layout();
  edgecloud::ExperienceChunk c = chunk_of_two_items(L);
  c.items.keys.clear();
  c.items.danger = {0, 1};
  c.items.loss_frames = 6;  // 2 items x 3 loss frames, every one a known step
  ExperienceShape sh{"run-a", L.size(), 0, 0};
  sh.layout = L;
  sh.reward_bound = 50.0;
  const std::string good = encode_experience(c, "run-a", 1);
  ASSERT_TRUE(std::holds_alternative<edgecloud::ExperienceChunk>(decode_experience(good, sh, any_edge)));
  auto at = [&](size_t item, int frame, size_t off) {
    return static_cast<int>(item * L.size() + L.frame_begin(frame) + off);
  };
  auto refused_with = [&](int index, float value) {
    wire::Experience m;
    EXPECT_TRUE(m.ParseFromString(good));
    m.set_payload(index, value);
    const Decoded d = decode_experience(m.SerializeAsString(), sh, any_edge);
    return std::holds_alternative<Refused>(d) && std::get<Refused>(d).reason == Refusal::kRange;
  };
  EXPECT_TRUE(refused_with(static_cast<int>(L.size() + 2), 1.5f));         // recurrent state of item 1
  EXPECT_TRUE(refused_with(at(0, 1, L.obs_off() + 4), 1e30f));             // the 1e30 poisoning
  EXPECT_TRUE(refused_with(at(1, 0, L.obs_off()), -11.0f));                // beyond the clip
  EXPECT_TRUE(refused_with(at(0, 2, L.state_off() + 3), 20.0f));
  EXPECT_TRUE(refused_with(at(0, 0, L.action_off() + 1), 1.2f));
  EXPECT_TRUE(refused_with(at(1, 3, L.reward_off() + 2), 51.0f));          // beyond the run's reward bound
  EXPECT_TRUE(refused_with(at(0, 4, L.alive_off()), 0.5f));
  EXPECT_TRUE(refused_with(at(1, 5, L.terminal_off()), 2.0f));
  EXPECT_TRUE(refused_with(at(0, 1, L.team_off()), -1e6f));
  EXPECT_FALSE(refused_with(at(0, 1, L.obs_off()), 5.0f));                  // the clip itself is fine
  EXPECT_FALSE(refused_with(at(1, 3, L.reward_off()), -49.0f));
  // The bound comes from the run's weights.
  sim::RewardConfig r;
  const double b = reward_bound(r, 7);
  EXPECT_GT(b, r.crash_penalty + r.goal_bonus);
  r.crash_penalty *= 100;
  EXPECT_GT(reward_bound(r, 7), b);
}

TEST(Wire, TheLearnersCountsComeFromTheItemsNotFromTheEdge) {
  // With the run's layout the cloud counts world decisions as the loss
  // frames the items hold and UAV decisions as the UAVs flying in them; the
  // edge's own totals (each inside its bound) cannot end a run early.
  const rl::SequenceLayout L = small_layout();
  edgecloud::ExperienceChunk c = chunk_of_two_items(L);
  // Item 1's last loss frame has no known outcome (its episode ended before
  // it), and one UAV of item 0 no longer flies in its second loss frame.
  c.items.payload[L.size() + L.frame_begin(4) + L.step_ok_off()] = 0.0f;
  c.items.payload[L.frame_begin(3) + L.alive_off() + 1] = 0.0f;
  c.items.keys.clear();
  c.items.danger = {0, 0};
  c.items.loss_frames = 5;
  c.env_steps = 40;  // the edge's word: a budget of 1,000 would be gone in 25 messages
  c.uav_decisions = 120;
  ExperienceShape sh{"run-a", L.size(), 0, 0};
  sh.layout = L;
  sh.reward_bound = 50.0;
  sh.n_uav = 3;
  sh.length = 3;
  sh.max_env_steps = 1000;
  const Decoded d = decode_experience(encode_experience(c, "run-a", 1), sh, any_edge);
  ASSERT_TRUE(std::holds_alternative<edgecloud::ExperienceChunk>(d));
  const auto& got = std::get<edgecloud::ExperienceChunk>(d);
  EXPECT_EQ(got.env_steps, 5);
  EXPECT_EQ(got.uav_decisions, 5 * 3 - 1);
  EXPECT_EQ(got.items.loss_frames, 5);
  // A message whose loss-frame count disagrees with its items is forged.
  for (int64_t claimed : {4, 6}) {
    c.items.loss_frames = claimed;
    const Decoded bad = decode_experience(encode_experience(c, "run-a", 1), sh, any_edge);
    ASSERT_EQ(refusal_of(bad), Refusal::kShape) << claimed;
    EXPECT_NE(std::get<Refused>(bad).detail.find("items hold 5"), std::string::npos) << std::get<Refused>(bad).detail;
  }
  // Without the layout (a transport test's bare cloud) the edge's totals stand.
  ExperienceShape bare{"run-a", L.size(), 0, 0};
  c.items.loss_frames = 5;
  const Decoded b = decode_experience(encode_experience(c, "run-a", 1), bare, any_edge);
  ASSERT_TRUE(std::holds_alternative<edgecloud::ExperienceChunk>(b));
  EXPECT_EQ(std::get<edgecloud::ExperienceChunk>(b).env_steps, 40);
}

TEST(Wire, PolicyAndSpecRoundTripAndRefuseOthers) {
  edgecloud::PolicySnapshot p;
  p.version = 9;
  p.actor_bytes = std::string("actor\0bytes", 11);
  p.env_steps = 1234;
  p.final = true;
  const edgecloud::PolicySnapshot q = decode_policy(encode_policy(p, "run-a"), "run-a");
  EXPECT_EQ(q.version, 9u);
  EXPECT_EQ(q.actor_bytes, p.actor_bytes);
  EXPECT_EQ(q.env_steps, 1234);
  EXPECT_TRUE(q.final);
  EXPECT_THROW(decode_policy(encode_policy(p, "run-a"), "run-b"), UserError);
  EXPECT_THROW(decode_policy("\xff\xff garbage", "run-a"), UserError);

  RunSpec s;
  s.run = "run-a";
  s.algo = "qmix";
  s.uav = "fixedwing";
  s.scenario = "episode:\n  n_uav: 3\n";
  s.scenario_is_yaml = true;
  s.obstacles = 12;
  s.seed = 5;
  s.collection.random_steps = 4000;
  s.collection.epsilon_decay_steps = 999;
  s.collection.predictor.on = true;
  s.collection.predictor.embedding_dim = 16;
  s.expert = "pico";
  s.item_size = 1000;
  s.key_dim = 21;
  s.stream_maxlen = 64;
  s.backlog_limit = 4;
  const RunSpec t = decode_spec(encode_spec(s), "run-a");
  EXPECT_EQ(t.algo, "qmix");
  EXPECT_EQ(t.uav, "fixedwing");
  EXPECT_EQ(t.scenario, s.scenario);
  EXPECT_TRUE(t.scenario_is_yaml);
  EXPECT_EQ(t.obstacles, 12);
  EXPECT_EQ(t.collection.random_steps, 4000);
  EXPECT_EQ(t.collection.epsilon_decay_steps, 999);
  EXPECT_TRUE(t.collection.predictor.on);
  EXPECT_EQ(t.collection.predictor.embedding_dim, 16);
  EXPECT_EQ(t.expert, "pico");
  EXPECT_EQ(t.item_size, 1000u);
  EXPECT_EQ(t.stream_maxlen, 64u);
  EXPECT_EQ(t.backlog_limit, 4u);
  EXPECT_THROW(decode_spec(encode_spec(s), "run-b"), UserError);

  EdgeStatus e;
  e.edge = "edge-3";
  e.env_steps = 50;
  e.dropped = 2;
  const EdgeStatus f = decode_status(encode_status(e));
  EXPECT_EQ(f.edge, "edge-3");
  EXPECT_EQ(f.env_steps, 50);
  EXPECT_EQ(f.dropped, 2);
}

TEST(Broker, ParsesAddressesAndRefusesBadOnes) {
  const BrokerAddress a = BrokerAddress::parse("redis://coadm-edge@10.0.0.5:6380");
  EXPECT_EQ(a.user, "coadm-edge");
  EXPECT_EQ(a.host, "10.0.0.5");
  EXPECT_EQ(a.port, 6380);
  EXPECT_FALSE(a.loopback());
  EXPECT_TRUE(BrokerAddress::parse("redis://127.0.0.1:6379").loopback());
  EXPECT_TRUE(BrokerAddress::parse("redis://localhost:6379/").loopback());
  EXPECT_TRUE(BrokerAddress::parse("redis://127.8.9.10:6379").loopback());
  EXPECT_FALSE(BrokerAddress::parse("redis://127.example.com:6379").loopback());  // a name, not the loopback net
  EXPECT_FALSE(BrokerAddress::parse("redis://1270.0.0.1:6379").loopback());
  EXPECT_EQ(BrokerAddress::parse("redis://[::1]:7000").host, "::1");
  for (const char* bad : {"127.0.0.1:6379", "redis://host", "redis://u:pw@host:1", "redis://h:99999", "http://h:1"}) {
    EXPECT_THROW(BrokerAddress::parse(bad), UserError) << bad;
  }
}

TEST(Broker, RefusesANonLoopbackBrokerWithoutPassword) {
  BrokerAddress a = BrokerAddress::parse("redis://coadm-edge@10.0.0.5:6380");
  EXPECT_THROW(check_broker_security(a), UserError);
  a.password = "secret";
  EXPECT_NO_THROW(check_broker_security(a));
  EXPECT_NO_THROW(check_broker_security(BrokerAddress::parse("redis://127.0.0.1:6379")));
}

TEST(Broker, PasswordFilesMustBePrivate) {
  const std::filesystem::path p =
      std::filesystem::temp_directory_path() / ("coadm_wire_test_" + std::to_string(::getpid()) + ".pass");
  std::ofstream(p) << "s3cret\n";
  ::chmod(p.c_str(), 0644);
  EXPECT_THROW(read_password_file(p.string()), UserError);
  ::chmod(p.c_str(), 0600);
  EXPECT_EQ(read_password_file(p.string()), "s3cret");
  std::ofstream(p, std::ios::trunc) << "\n";
  EXPECT_THROW(read_password_file(p.string()), UserError);
  std::filesystem::remove(p);
  EXPECT_THROW(read_password_file(p.string()), UserError);
}

}  // namespace coadm::edgecloud
