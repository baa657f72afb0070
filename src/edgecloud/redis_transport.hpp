// The Redis transport: the four interfaces of dist/transport.hpp between
// separate edge and cloud processes, through a broker (DESIGN.md section 6).
//
// Keys of run NAME (RunKeys; messages: dist/wire.proto):
//   coadm:NAME:experience    stream of Experience messages (field "m"), bounded
//                            by XADD MAXLEN ~ (RunSpec::stream_maxlen), read by the
//                            consumer group "learners" as consumer "cloud"
//   coadm:NAME:spec          RunSpec (the cloud writes it at start)
//   coadm:NAME:actor         Policy, the newest actor; coadm:NAME:actor:version
//                            its version ("V", "V final" for the run's last);
//                            channel coadm:NAME:actor:notify
//   coadm:NAME:edges         hash, edge id -> EdgeStatus
//   coadm:NAME:read          the stream id up to which the cloud has read (it
//                            sets it every 250 ms, expiring after 5 s)
//
// Edge (EdgeLink): push() never waits for the learner: the chunk goes into a
// bounded buffer; when it is full push waits up to a second for the sender
// while the broker is connected, and drops the oldest (counted) while the
// broker is away or after that second; one background thread
// sends the buffer (XADD), refreshes the edge's status every second, and
// polls the actor's version every poll_ms, fetching the actor when the key
// changes; latest(have) returns it whenever its version differs from `have`
// (a resumed cloud publishes its checkpoint's version, lower than the one
// flown, and its actor is the one to fly). While the broker is
// away the thread reconnects with backoff (100 ms doubling to 5 s) and the
// collector keeps flying the actor it has.
// Flow control (Reverb's rate limiter, on the broker): an edge remembers the
// ids of the messages it added; those above the cloud's read position are
// unread. While backlog_limit of them are, backlogged() is true and the edge
// pauses collecting, so edges do not burn CPU on experience the stream would
// trim unread, and each edge's share stays fair. A pause lasts at most 2 s
// without a message sent (then one goes out), so a read position that lags
// (a resumed cloud, a restarted broker) slows an edge but cannot stop it. The read key expires when
// the cloud is away: edges then collect on (MAXLEN bounds the stream).
//
// Cloud (CloudLink): pop() reads the group (XREADGROUP ... BLOCK), decodes
// and validates every entry (dist/wire.hpp): a refused entry is logged,
// counted by reason and acknowledged at once; an accepted one stays pending
// until commit(), which the learner calls after each checkpoint, so a cloud
// killed between checkpoints is handed, when it resumes, every entry its last
// checkpoint does not hold (its pending entries first, then new ones; at
// least once). MAXLEN trims pending entries too, so the cloud asks for a
// checkpoint whenever half the stream's length is unacknowledged
// (wants_commit). After a broken connection the cloud reads its pending list
// again, so a reply lost on the way is not lost to the run. Entries
// trimmed by MAXLEN before they were read are lost to the run: the stream is
// a FIFO of bounded memory, like Reverb's tables (the edges' counters and the
// cloud's "missing" count show it). After every reconnection the cloud writes
// the spec and its newest actor again and recreates the group when it is
// gone, so a broker restarted without its data serves the run again.
#pragma once

#include <algorithm>
#include <array>
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <memory>
#include <mutex>
#include <optional>
#include <map>
#include <set>
#include <string>
#include <thread>

#include "edgecloud/redis.hpp"
#include "edgecloud/transport.hpp"
#include "edgecloud/wire.hpp"

namespace coadm::edgecloud {

struct RunKeys {
  std::string experience, spec, actor, actor_version, actor_notify, edges, read;
  static constexpr const char* kGroup = "learners";
  // Throws UserError unless the name is 1-64 of [A-Za-z0-9_.-].
  static RunKeys of(const std::string& run);
};

class EdgeLink final : public edgecloud::ExperienceSink, public edgecloud::PolicySource {
 public:
  struct Options {
    BrokerAddress broker;
    std::string run, edge;
    size_t buffer_messages = 32;  // chunks held while the broker is slow or away
    size_t stream_maxlen = 256;
    size_t backlog_limit = 4;
    int worlds = 0;
    std::chrono::milliseconds poll{200};
    const std::atomic<bool>* interrupt = nullptr;  // wait_first gives up when set
  };
  explicit EdgeLink(Options o);
  ~EdgeLink() override;  // close()

  bool push(edgecloud::ExperienceChunk&& chunk) override;
  std::optional<edgecloud::PolicySnapshot> latest(uint64_t have) override;
  std::optional<edgecloud::PolicySnapshot> wait_first() override;
  // Sends what is buffered for up to `flush` and stops the thread.
  void close(std::chrono::milliseconds flush = std::chrono::milliseconds(2000));

  // The collector's counters, for the edge's status.
  void report(int64_t env_steps, double steps_per_s, uint64_t policy_version);
  struct Counters {
    int64_t sent = 0, dropped = 0, buffered = 0, reconnects = 0;
    bool connected = false;
  };
  Counters counters() const;
  // backlog_limit or more of this edge's messages are unread: pause collecting.
  bool backlogged() const { return backlogged_.load(std::memory_order_relaxed); }

 private:
  void loop();
  void rethrow_fatal() const;  // the thread met a refusal (credentials): UserError

  Options o_;
  RunKeys keys_;
  mutable std::mutex mu_;
  std::condition_variable cv_;
  std::deque<edgecloud::ExperienceChunk> buffer_;
  std::optional<edgecloud::PolicySnapshot> policy_;
  EdgeStatus status_;
  Counters counters_;
  std::string fatal_;
  uint64_t seq_ = 0, epoch_ = 0;
  std::atomic<bool> backlogged_{false};
  bool closing_ = false;
  std::chrono::steady_clock::time_point flush_deadline_{};
  std::thread thread_;
};

class CloudLink final : public edgecloud::ExperienceSource, public edgecloud::PolicyPublisher {
 public:
  struct Options {
    BrokerAddress broker;
    std::string run;
    ExperienceShape shape;
    bool resume = false;  // continue from the group's pending entries
    std::string consumer = "cloud";
    size_t stream_maxlen = 256;  // the spec's (wants_commit)
  };
  explicit CloudLink(Options o);

  // Prepares the broker for the run (a fresh run: the run's experience,
  // actor and read position are removed and the group created; a resumed
  // one: the group is kept; edge registrations stay either way) and publishes
  // the spec. Retries with backoff until the broker answers or interrupt is
  // set; throws BrokerAuthError when it refuses the credentials.
  void start(const RunSpec& spec, const std::atomic<bool>* interrupt = nullptr);

  std::optional<edgecloud::ExperienceChunk> pop(std::chrono::milliseconds timeout) override;
  void commit() override;
  // True when half the stream's length has been read since the last commit:
  // a checkpoint now keeps MAXLEN from trimming what a restarted cloud would
  // be handed (the trainer checkpoints early).
  bool wants_commit() const override {
    return redis_.connected() && popped_.size() >= std::max<size_t>(1, o_.stream_maxlen / 2);
  }
  // The last ingested (popped) message number of every edge epoch, as JSON
  // {"EDGE/EPOCH": SEQ}; a message at or below it is a duplicate (a retried
  // XADD, an entry redelivered after a restart), acknowledged and counted,
  // never handed to the learner twice.
  nlohmann::json ingestion_state() const override;
  void restore_ingestion_state(const nlohmann::json& state) override;
  void publish(edgecloud::PolicySnapshot snapshot) override;
  // Retries an actor not yet published (the final one, when the broker is
  // away at the end) for up to `limit`; false when it still is not.
  bool flush(std::chrono::milliseconds limit);

  struct Counters {
    int64_t accepted = 0, redelivered = 0, missing = 0, acked = 0, reconnects = 0;
    int64_t duplicates = 0;  // messages taken already (dropped, acknowledged)
    std::array<int64_t, kNumRefusals> refused{};
    int64_t refused_total() const;
  };
  const Counters& counters() const { return counters_; }

 private:
  bool ensure_connected();  // false while the broker is away (backoff)
  void create_group();
  std::string group_position();  // the group's last delivered id ("0-0": none)
  void lost_connection(const BrokerError& e);
  void read(std::chrono::milliseconds block);
  void take(const std::string& id, std::string_view bytes, bool pending);
  bool known_edge(const std::string& edge);
  void flush_publish();
  void ack(std::vector<std::string>& ids);
  void publish_read(bool force = false);  // the read position, at most every 250 ms
  using Clock = std::chrono::steady_clock;

  Options o_;
  RunKeys keys_;
  Redis redis_;
  Backoff backoff_;
  bool was_connected_ = false;
  bool pending_phase_;
  std::string pending_from_ = "0";
  std::deque<std::pair<std::string, edgecloud::ExperienceChunk>> ready_;
  std::vector<std::string> popped_, refused_ids_;
  std::set<std::string> held_;  // accepted, not yet acknowledged (in ready_ or popped_)
  std::set<std::string> edges_;
  // Highest message number per "EDGE/EPOCH": seen_ at take (what is staged),
  // ingested_ at pop (what the learner has; the checkpoint's).
  std::map<std::string, uint64_t> seen_, ingested_;
  std::chrono::steady_clock::time_point edges_checked_{};
  std::optional<edgecloud::PolicySnapshot> unpublished_, published_;
  std::string spec_bytes_;  // set again after a reconnection (a broker that lost its data)
  Clock::time_point read_at_{};
  std::string last_read_;  // the id of the newest entry read
  Counters counters_;
};

}  // namespace coadm::edgecloud
