// The Redis transport against a private redis-server on 127.0.0.1 (started
// and stopped by each test): delivery and acknowledgement, a restarted
// cloud's pending entries, the cloud's refusals through the broker, the ACL
// users' rights and wrong passwords, an edge through a broker crash, and the
// edges' flow control. Every wait is bounded.
#include "edgecloud/redis_transport.hpp"

#include <gtest/gtest.h>

#include <chrono>
#include <functional>
#include <thread>

#include "support/edgecloud_messages.hpp"
#include "support/redis_server.hpp"
#include "wire.pb.h"

namespace coadm::edgecloud {

namespace {

using namespace std::chrono_literals;
using testing::sample_chunk;
using testing::RedisServer;

const std::string kRun = "t";

ExperienceShape shape() { return ExperienceShape{kRun, testing::kItem, testing::kKey, testing::kNodes}; }

RunSpec spec() {
  RunSpec s;
  s.run = kRun;
  s.backlog_limit = 1000;
  return s;
}

CloudLink::Options cloud_options(const RedisServer& r, bool resume = false) {
  CloudLink::Options o;
  o.broker = r.cloud();
  o.run = kRun;
  o.shape = shape();
  o.resume = resume;
  return o;
}

EdgeLink::Options edge_options(const RedisServer& r, const std::string& id = "edge-1") {
  EdgeLink::Options o;
  o.broker = r.edge();
  o.run = kRun;
  o.edge = id;
  o.poll = 50ms;
  o.backlog_limit = 1000;
  return o;
}

bool eventually(const std::function<bool()>& ok, std::chrono::milliseconds limit = 10s) {
  const auto until = std::chrono::steady_clock::now() + limit;
  while (std::chrono::steady_clock::now() < until) {
    if (ok()) return true;
    std::this_thread::sleep_for(20ms);
  }
  return ok();
}

// Pops until n chunks came or the limit passed.
std::vector<edgecloud::ExperienceChunk> pop_n(CloudLink& cloud, size_t n, std::chrono::milliseconds limit = 10s) {
  std::vector<edgecloud::ExperienceChunk> got;
  eventually(
      [&] {
        if (auto c = cloud.pop(20ms)) got.push_back(std::move(*c));
        return got.size() >= n;
      },
      limit);
  return got;
}

long long pending(const RedisServer& r) {
  Redis admin(r.admin());
  return admin.checked({"XPENDING", "coadm:t:experience", RunKeys::kGroup}).at(0).integer();
}

void register_edge(const RedisServer& r, const std::string& id) {
  Redis admin(r.admin());
  EdgeStatus s;
  s.edge = id;
  admin.checked({"HSET", "coadm:t:edges", id, encode_status(s)});
}

}  // namespace

TEST(RedisTransport, DeliversValidatedChunksAndAcknowledgesAfterCommit) {
  RedisServer server;
  CloudLink cloud(cloud_options(server));
  cloud.start(spec());
  EdgeLink edge(edge_options(server));
  for (int k = 0; k < 5; ++k) {
    edgecloud::ExperienceChunk c = sample_chunk();
    c.env_steps = 10 + k;
    ASSERT_TRUE(edge.push(std::move(c)));
  }
  const std::vector<edgecloud::ExperienceChunk> got = pop_n(cloud, 5);
  ASSERT_EQ(got.size(), 5u);
  for (int k = 0; k < 5; ++k) {
    EXPECT_EQ(got[static_cast<size_t>(k)].env_steps, 10 + k);  // in order
    EXPECT_EQ(got[static_cast<size_t>(k)].edge, "edge-1");
    EXPECT_EQ(got[static_cast<size_t>(k)].items.payload, sample_chunk().items.payload);
  }
  EXPECT_EQ(cloud.counters().accepted, 5);
  EXPECT_EQ(pending(server), 5);  // in the replay, not yet in a checkpoint
  cloud.commit();
  EXPECT_EQ(pending(server), 0);

  // Actors: the first, a newer one, and the final one.
  edgecloud::PolicySnapshot p;
  p.version = 3;
  p.actor_bytes = "actor-v3";
  cloud.publish(p);
  const auto first = edge.wait_first();
  ASSERT_TRUE(first);
  EXPECT_EQ(first->version, 3u);
  EXPECT_EQ(first->actor_bytes, "actor-v3");
  EXPECT_FALSE(edge.latest(3));
  p.version = 4;
  p.actor_bytes = "actor-v4";
  cloud.publish(p);
  EXPECT_TRUE(eventually([&] { return edge.latest(3).has_value(); }));
  EXPECT_EQ(edge.latest(3)->actor_bytes, "actor-v4");
  p.final = true;
  cloud.publish(p);
  EXPECT_TRUE(eventually([&] { auto s = edge.latest(4); return s && s->final; }));
}

TEST(RedisTransport, ARestartedCloudIsHandedWhatItsCheckpointDoesNotHold) {
  RedisServer server;
  EdgeLink edge(edge_options(server));
  {
    CloudLink cloud(cloud_options(server));
    cloud.start(spec());
    for (int k = 0; k < 4; ++k) {
      edgecloud::ExperienceChunk c = sample_chunk();
      c.env_steps = 10 + k;
      edge.push(std::move(c));
    }
    ASSERT_EQ(pop_n(cloud, 2).size(), 2u);
    cloud.commit();  // chunks 1, 2 are in a checkpoint
    ASSERT_EQ(pop_n(cloud, 2).size(), 2u);
    // killed here: chunks 3, 4 were ingested but never checkpointed
  }
  CloudLink again(cloud_options(server, /*resume=*/true));
  again.start(spec());
  edgecloud::ExperienceChunk c = sample_chunk();
  c.env_steps = 14;
  edge.push(std::move(c));
  const std::vector<edgecloud::ExperienceChunk> got = pop_n(again, 3);
  ASSERT_EQ(got.size(), 3u);
  EXPECT_EQ(got[0].env_steps, 12);
  EXPECT_EQ(got[1].env_steps, 13);
  EXPECT_EQ(got[2].env_steps, 14);
  EXPECT_EQ(again.counters().redelivered, 2);
  EXPECT_FALSE(again.pop(100ms));  // nothing twice
}

// What an edge's XADD puts on the stream (as the edge user).
void xadd(const RedisServer& r, const std::string& bytes) {
  Redis edge(r.edge());
  edge.checked({"XADD", "coadm:t:experience", "*", "m", bytes});
}

std::string message(int64_t env_steps, uint64_t seq, uint64_t epoch, const std::string& edge = "edge-1") {
  edgecloud::ExperienceChunk c = sample_chunk();
  c.edge = edge;
  c.env_steps = env_steps;
  return encode_experience(c, kRun, seq, epoch);
}

TEST(RedisTransport, ARetriedXaddIsIngestedOnce) {
  RedisServer server;
  register_edge(server, "edge-1");
  CloudLink cloud(cloud_options(server));
  cloud.start(spec());
  // The XADD of seq 2 timed out at the edge but reached the stream: the edge sends it again.
  xadd(server, message(11, 1, 77));
  xadd(server, message(12, 2, 77));
  xadd(server, message(12, 2, 77));
  xadd(server, message(13, 3, 77));
  xadd(server, message(21, 1, 78));  // the same edge id restarted: a new epoch counts from 1
  const std::vector<edgecloud::ExperienceChunk> got = pop_n(cloud, 4);
  ASSERT_EQ(got.size(), 4u);
  EXPECT_EQ(got[0].env_steps, 11);
  EXPECT_EQ(got[1].env_steps, 12);
  EXPECT_EQ(got[2].env_steps, 13);
  EXPECT_EQ(got[3].env_steps, 21);
  EXPECT_FALSE(cloud.pop(200ms));
  EXPECT_EQ(cloud.counters().duplicates, 1);
  EXPECT_EQ(cloud.ingestion_state(), (nlohmann::json{{"edge-1/77", 3}, {"edge-1/78", 1}}));
}

TEST(RedisTransport, ACloudKilledAfterItsCheckpointButBeforeItsAcknowledgementIngestsEveryMessageOnce) {
  RedisServer server;
  register_edge(server, "edge-1");
  nlohmann::json checkpointed;
  std::vector<int64_t> ingested;  // by the learner, over both sessions, as the checkpoints keep them
  {
    CloudLink cloud(cloud_options(server));
    cloud.start(spec());
    for (uint64_t k = 1; k <= 5; ++k) xadd(server, message(10 + static_cast<int64_t>(k), k, 5));
    for (const auto& c : pop_n(cloud, 2)) ingested.push_back(c.env_steps);
    checkpointed = cloud.ingestion_state();  // the checkpoint is written ...
    // ... and the cloud is killed before commit() acknowledges: 1 and 2 stay pending.
    ASSERT_EQ(pop_n(cloud, 1).size(), 1u);  // 3 was ingested after the checkpoint: lost with the process
  }
  EXPECT_EQ(pending(server), 5);  // all read by the killed cloud (in one batch), none acknowledged
  CloudLink again(cloud_options(server, /*resume=*/true));
  again.restore_ingestion_state(checkpointed);
  again.start(spec());
  for (const auto& c : pop_n(again, 3)) ingested.push_back(c.env_steps);
  EXPECT_FALSE(again.pop(200ms));
  EXPECT_EQ(ingested, (std::vector<int64_t>{11, 12, 13, 14, 15}));  // every message once
  EXPECT_EQ(again.counters().duplicates, 2);                         // 1 and 2, redelivered
  again.commit();
  EXPECT_EQ(pending(server), 0);
  EXPECT_THROW(again.restore_ingestion_state(nlohmann::json::array()), UserError);
  EXPECT_THROW(again.restore_ingestion_state(nlohmann::json{{"edge-1/5", -1}}), UserError);
}

TEST(RedisTransport, RefusesBadMessagesWithACountedReasonAndKeepsThemFromTheLearner) {
  RedisServer server;
  CloudLink cloud(cloud_options(server));
  cloud.start(spec());
  register_edge(server, "edge-1");
  Redis admin(server.admin());
  auto add = [&](const std::string& bytes) { admin.checked({"XADD", "coadm:t:experience", "*", "m", bytes}); };
  auto with = [](const std::function<void(wire::Experience&)>& change) {
    wire::Experience m;
    m.ParseFromString(encode_experience(sample_chunk(), kRun, 1));
    change(m);
    return m.SerializeAsString();
  };
  add("not a protobuf \xff\xff\xff");                                               // malformed
  add(with([](wire::Experience& m) { m.set_protocol(99); }));                       // protocol
  add(encode_experience(sample_chunk(), "another-run", 1));                         // run
  add(with([](wire::Experience& m) { m.set_edge("intruder"); }));                   // edge
  add(with([](wire::Experience& m) { m.set_item_size(11); }));                      // shape
  add(with([](wire::Experience& m) { m.set_payload(0, std::nanf("")); }));          // non-finite
  edgecloud::ExperienceChunk good = sample_chunk();
  good.env_steps = 99;
  add(encode_experience(good, kRun, 2));
  const std::vector<edgecloud::ExperienceChunk> got = pop_n(cloud, 1);
  ASSERT_EQ(got.size(), 1u);
  EXPECT_EQ(got[0].env_steps, 99);
  EXPECT_FALSE(cloud.pop(200ms));
  const CloudLink::Counters& c = cloud.counters();
  for (Refusal r : {Refusal::kMalformed, Refusal::kProtocol, Refusal::kRun, Refusal::kEdge, Refusal::kShape,
                    Refusal::kNonFinite}) {
    EXPECT_EQ(c.refused[static_cast<size_t>(r)], 1) << to_string(r);
  }
  EXPECT_EQ(c.refused_total(), 6);
  EXPECT_EQ(c.accepted, 1);
  EXPECT_EQ(pending(server), 1);  // the refused ones are acknowledged at once, the good one waits
}

TEST(RedisTransport, TheBrokerRefusesWrongPasswordsAndEnforcesTheRoles) {
  RedisServer server;
  {
    Redis wrong(server.address("coadm-edge", "not-the-password"));
    EXPECT_THROW(wrong.connect(), BrokerAuthError);
    Redis nobody(server.address("", ""));  // the default user is off
    EXPECT_THROW(nobody.checked({"PING"}), BrokerAuthError);
  }
  EdgeLink::Options o = edge_options(server);
  o.broker.password = "not-the-password";
  EdgeLink refused(o);
  EXPECT_THROW(refused.wait_first(), UserError);

  Redis edge(server.edge());
  EXPECT_NO_THROW(edge.checked({"XADD", "coadm:t:experience", "*", "m", "x"}));
  EXPECT_NO_THROW(edge.checked({"GET", "coadm:t:actor"}));
  EXPECT_THROW(edge.checked({"SET", "coadm:t:actor", "forged"}), BrokerAuthError);       // only the cloud writes actors
  EXPECT_THROW(edge.checked({"GET", "coadm:t:experience"}), BrokerAuthError);            // write-only for edges
  EXPECT_THROW(edge.checked({"XREADGROUP", "GROUP", "learners", "x", "STREAMS", "coadm:t:experience", ">"}),
               BrokerAuthError);
  EXPECT_THROW(edge.checked({"DEL", "coadm:t:experience"}), BrokerAuthError);
  EXPECT_THROW(edge.checked({"FLUSHALL"}), BrokerAuthError);
  EXPECT_THROW(edge.checked({"GET", "other:key"}), BrokerAuthError);
  Redis cloud(server.cloud());
  EXPECT_NO_THROW(cloud.checked({"SET", "coadm:t:actor", "ok"}));
  EXPECT_THROW(cloud.checked({"FLUSHALL"}), BrokerAuthError);
  EXPECT_THROW(cloud.checked({"CONFIG", "SET", "requirepass", "x"}), BrokerAuthError);
}

TEST(RedisTransport, TheBrokerStoresNoEntryAboveItsLimitsWhoeverSendsIt) {
  RedisServer server;
  Redis admin(server.address("admin", "admin-pw"));
  EXPECT_EQ(admin.checked({"CONFIG", "GET", "maxmemory"}).at(1).str(), "4294967296");
  EXPECT_EQ(admin.checked({"CONFIG", "GET", "maxmemory-policy"}).at(1).str(), "noeviction");
  EXPECT_EQ(admin.checked({"CONFIG", "GET", "proto-max-bulk-len"}).at(1).str(), std::to_string(72 << 20));
  Redis edge(server.edge());
  EXPECT_NO_THROW(edge.checked({"XADD", "coadm:t:experience", "*", "m", std::string(1 << 20, 'x')}));
  // An entry above the message limit (64 MiB) is refused by the broker itself.
  const std::string huge(80u << 20, 'y');
  EXPECT_ANY_THROW(edge.checked({"XADD", "coadm:t:experience", "*", "m", huge}));
  Redis cloud(server.cloud());
  EXPECT_EQ(cloud.checked({"XLEN", "coadm:t:experience"}).integer(), 1);
  const std::string info(admin.checked({"INFO", "memory"}).str());
  const size_t at = info.find("used_memory:");
  ASSERT_NE(at, std::string::npos);
  EXPECT_LT(std::stoll(info.substr(at + 12)), int64_t{40} << 20) << "the broker kept the refused entry";
}

TEST(RedisTransport, AnEdgeCollectsOnThroughABrokerCrashWithBoundedMemoryAndReconnects) {
  RedisServer server;
  CloudLink cloud(cloud_options(server));
  cloud.start(spec());
  EdgeLink::Options o = edge_options(server);
  o.buffer_messages = 4;
  EdgeLink edge(o);
  edgecloud::PolicySnapshot p;
  p.version = 1;
  p.actor_bytes = "actor";
  cloud.publish(p);
  ASSERT_TRUE(edge.wait_first());
  ASSERT_TRUE(eventually([&] { return edge.counters().connected; }));

  server.kill9();
  const auto t0 = std::chrono::steady_clock::now();
  for (int k = 0; k < 12; ++k) {
    edgecloud::ExperienceChunk c = sample_chunk();
    c.env_steps = 100 + k;
    ASSERT_TRUE(edge.push(std::move(c)));
    EXPECT_LE(edge.counters().buffered, 5);  // the buffer, plus at most one message in flight
  }
  EXPECT_LT(std::chrono::steady_clock::now() - t0, 5s);  // never waits for the broker
  EXPECT_GE(edge.counters().dropped, 7);
  EXPECT_FALSE(edge.latest(1));  // keeps the actor it flies; nothing newer
  EXPECT_FALSE(cloud.pop(50ms));  // the cloud trains on

  server.start();  // same port, same data (AOF)
  EXPECT_TRUE(eventually([&] { return edge.counters().connected && edge.counters().reconnects >= 1; }));
  // What reaches the cloud: the buffer's newest 4 (and at most the one
  // message that was in flight when the broker died), the newest last.
  std::vector<edgecloud::ExperienceChunk> got;
  EXPECT_TRUE(eventually([&] {
    if (auto c = cloud.pop(20ms)) got.push_back(std::move(*c));
    return !got.empty() && got.back().env_steps == 111;
  }));
  ASSERT_GE(got.size(), 4u);
  EXPECT_LE(got.size(), 5u);
  EXPECT_EQ(got[got.size() - 4].env_steps, 108);
  EXPECT_GE(got.back().dropped_messages, 7);
  EXPECT_FALSE(cloud.pop(200ms));
  EXPECT_GE(cloud.counters().reconnects, 1);
  p.version = 2;
  cloud.publish(p);
  EXPECT_TRUE(eventually([&] { return edge.latest(1).has_value(); }));
}

TEST(RedisTransport, AResumedCloudsLowerVersionReplacesTheActorFlown) {
  RedisServer server;
  EdgeLink edge(edge_options(server));
  {
    CloudLink cloud(cloud_options(server));
    cloud.start(spec());
    edgecloud::PolicySnapshot p;
    p.version = 120;
    p.actor_bytes = "killed cloud's";
    cloud.publish(p);
    ASSERT_TRUE(edge.wait_first());
  }
  CloudLink again(cloud_options(server, /*resume=*/true));
  again.start(spec());
  edgecloud::PolicySnapshot p;
  p.version = 100;  // its checkpoint's
  p.actor_bytes = "resumed cloud's";
  again.publish(p);
  EXPECT_TRUE(eventually([&] { auto s = edge.latest(120); return s && s->actor_bytes == "resumed cloud's"; }));
  EXPECT_FALSE(edge.latest(100));
}

TEST(RedisTransport, TheFinalActorReleasesPausedEdges) {
  RedisServer server;
  CloudLink cloud(cloud_options(server));
  cloud.start(spec());
  EdgeLink::Options o = edge_options(server);
  o.backlog_limit = 2;
  EdgeLink edge(o);
  for (int k = 0; k < 2; ++k) edge.push(sample_chunk());
  ASSERT_TRUE(eventually([&] { return edge.backlogged(); }));
  edgecloud::PolicySnapshot p;
  p.version = 7;
  p.final = true;
  cloud.publish(p);
  EXPECT_TRUE(cloud.flush(2s));
  EXPECT_TRUE(eventually([&] { return !edge.backlogged(); }, 3s));
  EXPECT_TRUE(edge.latest(7)->final);
}

TEST(RedisTransport, APauseForTheCloudIsBoundedSoALaggingReadPositionCannotStopAnEdge) {
  RedisServer server;
  CloudLink cloud(cloud_options(server));
  cloud.start(spec());  // the cloud never reads in this test
  EdgeLink::Options o = edge_options(server);
  o.backlog_limit = 2;
  EdgeLink edge(o);
  for (int k = 0; k < 2; ++k) edge.push(sample_chunk());
  ASSERT_TRUE(eventually([&] { return edge.backlogged(); }));
  const auto paused = std::chrono::steady_clock::now();
  EXPECT_TRUE(eventually([&] { return !edge.backlogged(); }, 5s));  // about 2 s after the last message
  EXPECT_GE(std::chrono::steady_clock::now() - paused, 1500ms);
  edge.push(sample_chunk());  // the one message a pause lets out, then paused again
  EXPECT_TRUE(eventually([&] { return edge.backlogged(); }));
}

TEST(RedisTransport, AnEdgePausesWhileItsMessagesAreUnread) {
  RedisServer server;
  RunSpec s = spec();
  CloudLink cloud(cloud_options(server));
  cloud.start(s);
  EdgeLink::Options o = edge_options(server);
  o.backlog_limit = 3;
  EdgeLink edge(o);
  EXPECT_FALSE(edge.backlogged());
  for (int k = 0; k < 3; ++k) edge.push(sample_chunk());
  EXPECT_TRUE(eventually([&] { return edge.backlogged(); }));
  // It stays paused while the cloud reads nothing (several of its polls).
  std::this_thread::sleep_for(300ms);
  EXPECT_TRUE(edge.backlogged());
  EXPECT_EQ(pop_n(cloud, 3).size(), 3u);
  // The cloud's read position reaches the edge: it collects again.
  EXPECT_TRUE(eventually([&] {
    cloud.pop(20ms);
    return !edge.backlogged();
  }));
}

}  // namespace coadm::edgecloud
