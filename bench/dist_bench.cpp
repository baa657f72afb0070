// End-edge-cloud benchmarks (issue 11), against a private redis-server on
// 127.0.0.1 (tests/support/redis_server.hpp).
//   BM_Experience/redis/edges: world decisions per second delivered to a
//     consumer that drains as fast as it can, from `edges` collectors (one
//     thread each, 4 forest worlds of 7 multi-rotors, 20 obstacles, a
//     full-size actor) through the in-process transport (redis 0) or through
//     Redis (EdgeLink -> XADD -> stream -> XREADGROUP -> CloudLink, every
//     message encoded, decoded and validated) with coadm launch's broker
//     (no persistence, redis 1) or with AOF fsynced every second (redis 2).
//     The cost of the Redis path is 1 - redis/inprocess at the same edge count.
//   BM_Broadcast/poll_ms: a new actor (full-size file) from CloudLink::publish
//     until an edge's latest() returns it, with the edge polling every
//     poll_ms (200 is coadm edge's setting).
#include <benchmark/benchmark.h>

#include <malloc.h>

#include <atomic>
#include <chrono>
#include <memory>
#include <thread>

#include "core/rng.hpp"
#include "edgecloud/collector.hpp"
#include "edgecloud/redis_transport.hpp"
#include "rl/actor_model.hpp"
#include "sim/config.hpp"
#include "support/redis_server.hpp"

using namespace coadm;
using namespace std::chrono_literals;

namespace {

sim::WorldConfig bench_world() { return sim::resolve_world_config("multirotor", "forest", 20); }

rl::ActorModel bench_actor(const sim::WorldConfig& w) {
  sim::World world(w, 1);
  rl::ActorModel m(rl::ActorShape{world.layout().size, world.n_uav(), 128, 4});
  Rng rng(3);
  std::vector<float> p(m.shape().parameter_count());
  for (float& x : p) x = static_cast<float>(rng.normal() * 0.1);
  m.set_parameters(p);
  m.airframe = "multirotor";
  return m;
}

edgecloud::CollectorConfig bench_collector(int edge) {
  edgecloud::CollectorConfig cc;
  cc.num_envs = 4;
  cc.threads = 1;
  cc.seed = 11 + static_cast<uint64_t>(edge);
  return cc;
}

// Counts what reaches the learner's side.
struct Drain {
  std::atomic<int64_t> decisions{0};
  std::atomic<bool> stop{false};
  std::thread thread;
  template <class Source>
  void start(Source& source) {
    thread = std::thread([this, &source] {
      while (!stop.load()) {
        if (auto c = source.pop(std::chrono::milliseconds(5))) decisions += c->env_steps;
      }
    });
  }
  void join() {
    stop = true;
    thread.join();
  }
};

void BM_Experience(benchmark::State& state) {
  mallopt(M_MMAP_THRESHOLD, 32 << 20);  // as coadm edge and coadm cloud
  mallopt(M_TRIM_THRESHOLD, 256 << 20);
  const int mode = static_cast<int>(state.range(0));
  const bool redis = mode != 0;
  const int edges = static_cast<int>(state.range(1));
  const sim::WorldConfig w = bench_world();
  const rl::ActorModel actor = bench_actor(w);
  edgecloud::PolicySnapshot snap{1, actor.to_bundle().serialize()};

  std::unique_ptr<testing::RedisServer> server;
  std::unique_ptr<edgecloud::CloudLink> cloud;
  std::vector<std::unique_ptr<edgecloud::EdgeLink>> links;
  edgecloud::InProcessTransport local(64);
  Drain drain;
  if (redis) {
    server = std::make_unique<testing::RedisServer>(mode == 1 ? testing::RedisServer::Persistence::kLaunch
                                                              : testing::RedisServer::Persistence::kEverySec);
    rl::SequenceLayout L;
    {
      edgecloud::InProcessTransport probe;
      probe.publish(snap);
      edgecloud::Collector c(w, bench_collector(0), probe, probe);
      L = c.layout();
    }
    edgecloud::CloudLink::Options co;
    co.broker = server->cloud();
    co.run = "bench";
    co.shape = edgecloud::ExperienceShape{"bench", L.size(), L.key_dim(), 0};
    cloud = std::make_unique<edgecloud::CloudLink>(co);
    edgecloud::RunSpec spec;
    spec.run = "bench";
    spec.stream_maxlen = 4096;
    cloud->start(spec);
    cloud->publish(snap);
    for (int e = 0; e < edges; ++e) {
      edgecloud::EdgeLink::Options eo;
      eo.broker = server->edge();
      eo.run = "bench";
      eo.edge = "edge-" + std::to_string(e);
      eo.stream_maxlen = 4096;
      eo.backlog_limit = 1 << 20;  // no flow control: the consumer drains
      links.push_back(std::make_unique<edgecloud::EdgeLink>(eo));
    }
    drain.start(*cloud);
  } else {
    local.publish(snap);
    drain.start(local);
  }
  std::atomic<bool> stop{false};
  std::vector<std::thread> collectors;
  for (int e = 0; e < edges; ++e) {
    collectors.emplace_back([&, e] {
      edgecloud::ExperienceSink& sink = redis ? static_cast<edgecloud::ExperienceSink&>(*links[static_cast<size_t>(e)]) : local;
      edgecloud::PolicySource& source = redis ? static_cast<edgecloud::PolicySource&>(*links[static_cast<size_t>(e)]) : local;
      edgecloud::Collector c(w, bench_collector(e), sink, source);
      while (!stop.load() && c.step()) {
      }
    });
  }
  // Warm up: the first messages through (connections, first actor).
  while (drain.decisions.load() == 0) std::this_thread::sleep_for(1ms);
  const int64_t d0 = drain.decisions.load();
  const auto t0 = std::chrono::steady_clock::now();
  for (auto _ : state) std::this_thread::sleep_for(20ms);
  const double dt = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const int64_t d1 = drain.decisions.load();
  stop = true;
  local.close();
  for (auto& l : links) l->close(0ms);
  for (auto& t : collectors) t.join();
  drain.join();
  state.counters["world-decisions/s"] = static_cast<double>(d1 - d0) / dt;
  state.counters["UAV-decisions/s"] = 7.0 * static_cast<double>(d1 - d0) / dt;
}
BENCHMARK(BM_Experience)
    ->ArgNames({"redis", "edges"})
    ->Args({0, 1})
    ->Args({1, 1})
    ->Args({2, 1})
    ->Args({0, 2})
    ->Args({1, 2})
    ->Args({2, 2})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

void BM_Broadcast(benchmark::State& state) {
  const int poll_ms = static_cast<int>(state.range(0));
  testing::RedisServer server;
  const rl::ActorModel actor = bench_actor(bench_world());
  edgecloud::CloudLink::Options co;
  co.broker = server.cloud();
  co.run = "bench";
  edgecloud::CloudLink cloud(co);
  edgecloud::RunSpec spec;
  spec.run = "bench";
  cloud.start(spec);
  edgecloud::EdgeLink::Options eo;
  eo.broker = server.edge();
  eo.run = "bench";
  eo.edge = "edge-0";
  eo.poll = std::chrono::milliseconds(poll_ms);
  edgecloud::EdgeLink edge(eo);
  edgecloud::PolicySnapshot snap{1, actor.to_bundle().serialize()};
  cloud.publish(snap);
  edge.wait_first();
  uint64_t v = 1;
  for (auto _ : state) {
    snap.version = ++v;
    const auto t0 = std::chrono::steady_clock::now();
    cloud.publish(snap);
    while (!edge.latest(v - 1)) std::this_thread::sleep_for(100us);
    state.SetIterationTime(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
  }
  state.counters["actor_bytes"] = static_cast<double>(snap.actor_bytes.size());
}
BENCHMARK(BM_Broadcast)->ArgName("poll_ms")->Arg(1)->Arg(200)->Unit(benchmark::kMillisecond)->UseManualTime();

}  // namespace

BENCHMARK_MAIN();
