// The two interfaces between collection (edge) and learning (cloud), DESIGN.md
// section 6, and their in-process transport (threads and a bounded queue).
// The Redis transport (dist/redis_transport.hpp) implements the same four
// interfaces for separate edge and cloud processes; neither the collector nor
// the learner knows which one it has.
//
//   edge  --ExperienceSink::push-->   [transport]  --ExperienceSource::pop-->  cloud
//   edge  <--PolicySource::latest--   [transport]  <--PolicyPublisher::publish-- cloud
//
// Backpressure (in-process): push blocks while the queue is full, so
// collection never runs further ahead of learning than the queue's capacity.
// An edge behind Redis never blocks: its push drops the oldest buffered
// message when the broker is away for long (dropped_messages counts them).
#pragma once

#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <mutex>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "rl/predict/graph.hpp"
#include "rl/sequence.hpp"
#include "sim/vec_env.hpp"

namespace coadm::edgecloud {

// The learning types the roles carry.
using rl::SequenceItems;
namespace predict = rl::predict;

// A piece of one UAV's flight for the prediction network: consecutive graph
// frames (one per decision, oldest first); windows start at frames[first]
// (the frames before it are their history, already sent as window starts of
// the previous piece). A flight's pieces together give every frame that has
// a frame `horizon` decisions later exactly one window.
struct GraphSegment {
  std::vector<predict::GraphFrame> frames;
  int first = 0;
};

// What an edge sends: finished items plus the facts needed for logging.
struct ExperienceChunk {
  std::string edge = "local";
  uint64_t epoch = 0, seq = 0;    // the sending edge's incarnation and message number (Redis edges)
  uint64_t policy_version = 0;    // actor version that collected it
  int64_t env_steps = 0;          // world decisions since the previous chunk (all envs)
  int64_t uav_decisions = 0;      // policy decisions since the previous chunk
  SequenceItems items;
  std::vector<sim::EpisodeSummary> episodes;  // episodes finished since the previous chunk
  std::vector<char> by_expert;  // per episode: the expert flew some of its decisions
                                // (demonstrations or DAgger mixing; empty without an expert)
  // With the prediction network: its training data (rl/predict/online.hpp),
  // every UAV's graph frames since the previous chunk (see GraphSegment).
  std::vector<GraphSegment> graph_segments;
  int64_t dropped_messages = 0;  // the edge's buffer overflows so far (Redis edges)
};

// A published actor: an actor file's bytes (rl/actor_model.hpp) and its version.
struct PolicySnapshot {
  uint64_t version = 0;
  std::string actor_bytes;
  int64_t env_steps = -1;  // world decisions the learner had received (-1: unknown);
                           // an edge's behaviour schedules follow it
  bool final = false;      // the run is over: collectors stop
};

class ExperienceSink {
 public:
  virtual ~ExperienceSink() = default;
  // Blocks while the transport is full; false once it is closed.
  virtual bool push(ExperienceChunk&& chunk) = 0;
};

class ExperienceSource {
 public:
  virtual ~ExperienceSource() = default;
  // Waits up to timeout for a chunk; nullopt on timeout or when closed and empty.
  virtual std::optional<ExperienceChunk> pop(std::chrono::milliseconds timeout) = 0;
  // Everything popped so far is in a checkpoint written to disk (the
  // learner calls it after each checkpoint): a durable transport acknowledges
  // it, so a restarted learner is handed only what came after.
  virtual void commit() {}
  // The transport would like a checkpoint soon (so that it can commit).
  virtual bool wants_commit() const { return false; }
  // What the checkpoint keeps of the transport so that a restarted learner
  // ingests nothing twice (null: nothing), taken with the checkpoint; and
  // its restoration at a resume, before the first pop.
  virtual nlohmann::json ingestion_state() const { return nullptr; }
  virtual void restore_ingestion_state(const nlohmann::json& /*state*/) {}
};

class PolicySource {
 public:
  virtual ~PolicySource() = default;
  // The newest snapshot if its version is above `have`, else nullopt.
  virtual std::optional<PolicySnapshot> latest(uint64_t have) = 0;
  // Blocks until some snapshot exists or the transport closes (nullopt).
  virtual std::optional<PolicySnapshot> wait_first() = 0;
};

class PolicyPublisher {
 public:
  virtual ~PolicyPublisher() = default;
  virtual void publish(PolicySnapshot snapshot) = 0;
};

// Threads and a bounded queue in one process (the default of coadm train).
class InProcessTransport final : public ExperienceSink,
                                 public ExperienceSource,
                                 public PolicySource,
                                 public PolicyPublisher {
 public:
  explicit InProcessTransport(size_t queue_capacity = 4) : capacity_(queue_capacity) {}
  bool push(ExperienceChunk&& chunk) override;
  std::optional<ExperienceChunk> pop(std::chrono::milliseconds timeout) override;
  std::optional<PolicySnapshot> latest(uint64_t have) override;
  std::optional<PolicySnapshot> wait_first() override;
  void publish(PolicySnapshot snapshot) override;
  // Wakes every waiter; push then returns false, pop drains what is left.
  void close();
  size_t queued() const;

 private:
  mutable std::mutex mu_;
  std::condition_variable not_full_, not_empty_, has_policy_;
  std::deque<ExperienceChunk> queue_;
  size_t capacity_;
  bool closed_ = false;
  std::optional<PolicySnapshot> policy_;
};

}  // namespace coadm::edgecloud
