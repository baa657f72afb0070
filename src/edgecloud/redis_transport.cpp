#include "edgecloud/redis_transport.hpp"

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <charconv>
#include <random>
#include <regex>

#include "core/error.hpp"

namespace coadm::edgecloud {

using Clock = std::chrono::steady_clock;
using std::chrono::milliseconds;

namespace {

constexpr milliseconds kMaxPause{2000};  // an edge's longest pause for the cloud without sending

// "MS-SEQ" -> (MS, SEQ).
std::optional<std::pair<uint64_t, uint64_t>> parse_stream_id(std::string_view s) {
  const size_t dash = s.find('-');
  if (dash == std::string_view::npos) return std::nullopt;
  uint64_t ms = 0, seq = 0;
  if (std::from_chars(s.data(), s.data() + dash, ms).ec != std::errc() ||
      std::from_chars(s.data() + dash + 1, s.data() + s.size(), seq).ec != std::errc()) {
    return std::nullopt;
  }
  return std::make_pair(ms, seq);
}

}  // namespace

RunKeys RunKeys::of(const std::string& run) {
  static const std::regex re("^[A-Za-z0-9_.\\-]{1,64}$");
  if (!std::regex_match(run, re)) {
    throw UserError(fmt::format("--run '{}': a run name is 1 to 64 letters, digits, '_', '.' or '-'", run));
  }
  const std::string p = "coadm:" + run + ":";
  RunKeys k;
  k.experience = p + "experience";
  k.spec = p + "spec";
  k.actor = p + "actor";
  k.actor_version = p + "actor:version";
  k.actor_notify = p + "actor:notify";
  k.edges = p + "edges";
  k.read = p + "read";
  return k;
}

// ---------------------------------------------------------------- edge

EdgeLink::EdgeLink(Options o) : o_(std::move(o)), keys_(RunKeys::of(o_.run)) {
  // This process's incarnation: a restarted edge of the same id numbers its
  // messages from 1 again under another epoch.
  std::random_device rd;
  while (epoch_ == 0) epoch_ = (uint64_t{rd()} << 32) ^ rd() ^ static_cast<uint64_t>(Clock::now().time_since_epoch().count());
  COADM_CHECK(o_.buffer_messages >= 1, "EdgeLink: buffer of at least one message");
  status_.edge = o_.edge;
  status_.worlds = o_.worlds;
  thread_ = std::thread([this] { loop(); });
}

EdgeLink::~EdgeLink() { close(); }

void EdgeLink::rethrow_fatal() const {
  if (!fatal_.empty()) throw UserError(fatal_);
}

bool EdgeLink::push(edgecloud::ExperienceChunk&& chunk) {
  std::unique_lock<std::mutex> lock(mu_);
  rethrow_fatal();
  if (closing_) return false;
  chunk.edge = o_.edge;
  // While the broker takes messages, a full buffer waits for the sender (the
  // link's own pace, never the learner's); with the broker away it drops.
  cv_.wait_for(lock, milliseconds(1000), [&] {
    return buffer_.size() < o_.buffer_messages || !counters_.connected || closing_ || !fatal_.empty();
  });
  rethrow_fatal();
  if (buffer_.size() >= o_.buffer_messages) {
    buffer_.pop_front();  // the oldest experience is the least useful
    ++counters_.dropped;
  }
  chunk.dropped_messages = counters_.dropped;
  buffer_.push_back(std::move(chunk));
  counters_.buffered = static_cast<int64_t>(buffer_.size());
  cv_.notify_all();
  return true;
}

std::optional<edgecloud::PolicySnapshot> EdgeLink::latest(uint64_t have) {
  std::lock_guard<std::mutex> lock(mu_);
  rethrow_fatal();
  // Any other version: a resumed cloud may publish a lower one than the
  // actor flown (its checkpoint's), and its actor is the one to fly.
  if (policy_ && (policy_->version != have || policy_->final)) return policy_;
  return std::nullopt;
}

std::optional<edgecloud::PolicySnapshot> EdgeLink::wait_first() {
  std::unique_lock<std::mutex> lock(mu_);
  while (!policy_ && fatal_.empty() && !closing_) {
    if (o_.interrupt && o_.interrupt->load()) return std::nullopt;
    cv_.wait_for(lock, milliseconds(100));
  }
  rethrow_fatal();
  return policy_;
}

void EdgeLink::report(int64_t env_steps, double steps_per_s, uint64_t policy_version) {
  std::lock_guard<std::mutex> lock(mu_);
  status_.env_steps = env_steps;
  status_.steps_per_s = steps_per_s;
  status_.policy_version = policy_version;
}

EdgeLink::Counters EdgeLink::counters() const {
  std::lock_guard<std::mutex> lock(mu_);
  return counters_;
}

void EdgeLink::close(milliseconds flush) {
  {
    std::lock_guard<std::mutex> lock(mu_);
    if (!closing_) {
      closing_ = true;
      flush_deadline_ = Clock::now() + flush;
    }
    cv_.notify_all();
  }
  if (thread_.joinable()) thread_.join();
}

void EdgeLink::loop() {
  Redis redis(o_.broker, milliseconds(2000));
  Backoff backoff;
  Clock::time_point last_status{}, last_poll{};
  std::string seen_version;  // the actor version key's value last fetched
  std::deque<std::pair<uint64_t, uint64_t>> unread;  // ids of this edge's messages above the cloud's read position
  bool finished = false;                             // the run's final actor arrived
  Clock::time_point last_sent = Clock::now();
  bool ever = false, warned = false;
  std::optional<std::string> inflight;  // encoded, not yet accepted by the broker
  const std::string maxlen = std::to_string(std::max<size_t>(1, o_.stream_maxlen));
  while (true) {
    {
      std::unique_lock<std::mutex> lock(mu_);
      if (closing_ && ((buffer_.empty() && !inflight) || !redis.connected() || Clock::now() >= flush_deadline_)) break;
    }
    if (!redis.connected()) {
      if (!backoff.ready()) {
        std::unique_lock<std::mutex> lock(mu_);
        cv_.wait_for(lock, milliseconds(50), [&] { return closing_; });
        continue;
      }
      try {
        redis.connect();
        backoff.succeeded();
        std::lock_guard<std::mutex> lock(mu_);
        if (ever) ++counters_.reconnects;
        counters_.connected = true;
        if (warned) spdlog::info("edge {}: broker {} reachable again", o_.edge, o_.broker.url());
        ever = true;
        warned = false;
        last_status = {};
      } catch (const BrokerAuthError& e) {
        std::lock_guard<std::mutex> lock(mu_);
        fatal_ = e.what();
        cv_.notify_all();
        return;
      } catch (const BrokerError& e) {
        backoff.failed();
        if (!warned) spdlog::warn("edge {}: broker away ({}); collecting on, retrying", o_.edge, e.what());
        warned = true;
        continue;
      }
    }
    try {
      const auto now = Clock::now();
      if (now - last_status >= std::chrono::seconds(1)) {
        EdgeStatus s;
        {
          std::lock_guard<std::mutex> lock(mu_);
          status_.sent = counters_.sent;
          status_.buffered = counters_.buffered;
          status_.dropped = counters_.dropped;
          status_.reconnects = counters_.reconnects;
          status_.unix_time_s =
              std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
          s = status_;
        }
        redis.checked({"HSET", keys_.edges, o_.edge, encode_status(s)});
        last_status = now;
      }
      if (now - last_poll >= o_.poll) {
        last_poll = now;
        // Any change of the version key (a new actor, or the run's final one) fetches the actor.
        Reply v = redis.checked({"GET", keys_.actor_version});
        if (!v.is_nil() && v.str() != seen_version) {
          Reply a = redis.checked({"GET", keys_.actor});
          if (!a.is_nil()) {
            edgecloud::PolicySnapshot snap = decode_policy(a.str(), o_.run);
            seen_version = std::string(v.str());
            if (snap.final) finished = true;
            std::lock_guard<std::mutex> lock(mu_);
            policy_ = std::move(snap);
            cv_.notify_all();
          }
        }
        // Messages of this edge the cloud has not read (all, while it is away: none counted).
        Reply rd = redis.checked({"GET", keys_.read});
        if (rd.is_nil()) {
          unread.clear();
        } else if (const auto pos = parse_stream_id(rd.str())) {
          while (!unread.empty() && unread.front() <= *pos) unread.pop_front();
        }
        // Paused at most max_pause without sending: then one message goes
        // out (a cloud whose read position lags, e.g. after a broker restart,
        // reads it and moves on), so flow control can slow an edge, never stop it.
        backlogged_.store(!finished && unread.size() >= o_.backlog_limit && Clock::now() - last_sent < kMaxPause,
                          std::memory_order_relaxed);
      }
      if (!inflight) {
        std::unique_lock<std::mutex> lock(mu_);
        if (buffer_.empty()) {
          // Idle: wake for the next message, the next poll or 20 ms, whichever comes first.
          const auto until = std::min(Clock::now() + milliseconds(20), last_poll + o_.poll);
          if (!closing_) cv_.wait_until(lock, until, [&] { return closing_ || !buffer_.empty(); });
          if (buffer_.empty()) continue;
        }
        edgecloud::ExperienceChunk c = std::move(buffer_.front());
        buffer_.pop_front();
        counters_.buffered = static_cast<int64_t>(buffer_.size()) + 1;
        cv_.notify_all();
        lock.unlock();
        inflight = encode_experience(c, o_.run, ++seq_, epoch_);
      }
      Reply id = redis.checked({"XADD", keys_.experience, "MAXLEN", "~", maxlen, "*", "m", *inflight});
      inflight.reset();
      last_sent = Clock::now();
      if (const auto sid = parse_stream_id(id.str())) {
        unread.push_back(*sid);
        if (unread.size() > 4 * o_.backlog_limit + 64) unread.pop_front();
        if (!finished && unread.size() >= o_.backlog_limit) backlogged_.store(true, std::memory_order_relaxed);
      }
      std::lock_guard<std::mutex> lock(mu_);
      ++counters_.sent;
      counters_.buffered = static_cast<int64_t>(buffer_.size());
    } catch (const BrokerAuthError& e) {
      std::lock_guard<std::mutex> lock(mu_);
      fatal_ = e.what();
      cv_.notify_all();
      return;
    } catch (const UserError& e) {  // a policy message this edge cannot use
      std::lock_guard<std::mutex> lock(mu_);
      fatal_ = e.what();
      cv_.notify_all();
      return;
    } catch (const BrokerError& e) {
      redis.disconnect();
      backoff.failed();
      backlogged_.store(false, std::memory_order_relaxed);  // collect on while the broker is away
      std::lock_guard<std::mutex> lock(mu_);
      counters_.connected = false;
      cv_.notify_all();
      if (!warned) spdlog::warn("edge {}: broker away ({}); collecting on, retrying", o_.edge, e.what());
      warned = true;
    } catch (const std::exception& e) {  // anything else ends the edge with its message, not std::terminate
      std::lock_guard<std::mutex> lock(mu_);
      fatal_ = fmt::format("edge {}: {}", o_.edge, e.what());
      cv_.notify_all();
      return;
    }
  }
}

// ---------------------------------------------------------------- cloud

int64_t CloudLink::Counters::refused_total() const {
  int64_t s = 0;
  for (int64_t x : refused) s += x;
  return s;
}

CloudLink::CloudLink(Options o)
    : o_(std::move(o)), keys_(RunKeys::of(o_.run)), redis_(o_.broker, milliseconds(3000)),
      pending_phase_(o_.resume) {}

void CloudLink::start(const RunSpec& spec, const std::atomic<bool>* interrupt) {
  spec_bytes_ = encode_spec(spec);
  bool warned = false;
  while (true) {
    try {
      redis_.connect();
      if (!o_.resume) {
        // A fresh run forgets the experience and actors of an earlier one of
        // the same name; edge registrations stay (edges may already be waiting).
        redis_.checked({"DEL", keys_.experience, keys_.actor, keys_.actor_version, keys_.read});
      }
      create_group();
      redis_.checked({"SET", keys_.spec, spec_bytes_});
      // Edges count their unread messages from the start (the read key
      // exists before the first read): from the group's position when
      // resuming (what the killed cloud had read), the stream's start else.
      last_read_ = o_.resume ? group_position() : "0-0";
      publish_read(/*force=*/true);
      break;
    } catch (const BrokerError& e) {  // away, or still loading its data (-LOADING)
      redis_.disconnect();
      if (interrupt && interrupt->load()) throw UserError("interrupted while waiting for the broker");
      if (!warned) spdlog::warn("cloud: broker {} not ready ({}); retrying", o_.broker.url(), e.what());
      warned = true;
      backoff_.failed();
      std::this_thread::sleep_for(milliseconds(backoff_.delay_ms()));
    }
  }
  backoff_.succeeded();
  was_connected_ = true;
}

std::string CloudLink::group_position() {
  // XINFO GROUPS: a flat [name, value, ...] list per group.
  Reply groups = redis_.checked({"XINFO", "GROUPS", keys_.experience});
  for (size_t g = 0; g < groups.size(); ++g) {
    const Reply info = groups.at(g);
    std::string name, last;
    for (size_t i = 0; i + 1 < info.size(); i += 2) {
      if (info.at(i).str() == "name") name = std::string(info.at(i + 1).str());
      if (info.at(i).str() == "last-delivered-id") last = std::string(info.at(i + 1).str());
    }
    if (name == RunKeys::kGroup && !last.empty()) return last;
  }
  return "0-0";
}

void CloudLink::create_group() {
  Reply g = redis_.command({"XGROUP", "CREATE", keys_.experience, RunKeys::kGroup, "0", "MKSTREAM"});
  if (g.is_error() && g.str().substr(0, 9) != "BUSYGROUP") {
    throw BrokerError(fmt::format("XGROUP CREATE {}: {}", keys_.experience, std::string(g.str())));
  }
}

void CloudLink::lost_connection(const BrokerError& e) {
  redis_.disconnect();
  backoff_.failed();
  // Entries the broker delivered in a reply that never arrived whole are in
  // this consumer's pending list: read it again from the start (those
  // already held are skipped).
  pending_phase_ = true;
  pending_from_ = "0";
  spdlog::warn("cloud: broker away ({}); training on, retrying", e.what());
}

bool CloudLink::ensure_connected() {
  if (redis_.connected()) return true;
  if (!backoff_.ready()) return false;
  try {
    redis_.connect();
    create_group();
    backoff_.succeeded();
    if (was_connected_) {
      ++counters_.reconnects;
      spdlog::info("cloud: broker {} reachable again", o_.broker.url());
      if (!spec_bytes_.empty()) redis_.checked({"SET", keys_.spec, spec_bytes_});
      if (!unpublished_ && published_) unpublished_ = published_;
    }
    was_connected_ = true;
    return true;
  } catch (const BrokerError& e) {
    redis_.disconnect();
    if (backoff_.delay_ms() == 100) spdlog::warn("cloud: broker away ({}); training on, retrying", e.what());
    backoff_.failed();
    return false;
  }
}

bool CloudLink::known_edge(const std::string& edge) {
  if (edges_.count(edge)) return true;
  Reply r = redis_.checked({"HEXISTS", keys_.edges, edge});
  if (r.integer() == 1) {
    edges_.insert(edge);
    return true;
  }
  return false;
}

void CloudLink::take(const std::string& id, std::string_view bytes, bool pending) {
  if (pending && held_.count(id)) return;  // read before the connection broke, not yet acknowledged
  Decoded d = decode_experience(bytes, o_.shape, [this](const std::string& e) { return known_edge(e); });
  if (auto* r = std::get_if<Refused>(&d)) {
    const int64_t n = ++counters_.refused[static_cast<size_t>(r->reason)];
    if (n <= 10 || n % 1000 == 0) {
      spdlog::warn("cloud: refused experience {} ({}, {} so far): {}", id, to_string(r->reason), n, r->detail);
    }
    refused_ids_.push_back(id);
    return;
  }
  edgecloud::ExperienceChunk& c = std::get<edgecloud::ExperienceChunk>(d);
  uint64_t& seen = seen_[fmt::format("{}/{}", c.edge, c.epoch)];
  if (c.seq <= seen) {  // a retried XADD, or ingested before the checkpoint this cloud resumed from
    ++counters_.duplicates;
    refused_ids_.push_back(id);  // acknowledged: nothing to keep it for
    return;
  }
  seen = c.seq;
  ++counters_.accepted;
  if (pending) ++counters_.redelivered;
  held_.insert(id);
  ready_.emplace_back(id, std::move(c));
}

nlohmann::json CloudLink::ingestion_state() const {
  nlohmann::json j = nlohmann::json::object();
  for (const auto& [key, seq] : ingested_) j[key] = seq;
  return j;
}

void CloudLink::restore_ingestion_state(const nlohmann::json& state) {
  if (state.is_null()) return;  // a checkpoint of the in-process transport
  if (!state.is_object()) throw UserError("checkpoint: the transport's ingestion state is not an object");
  ingested_.clear();
  for (const auto& [key, seq] : state.items()) {
    if (!seq.is_number_unsigned()) throw UserError("checkpoint: the ingestion state of '" + key + "' is not a count");
    ingested_[key] = seq.get<uint64_t>();
  }
  seen_ = ingested_;
}

void CloudLink::read(milliseconds block) {
  if (pending_phase_) {
    Reply r = redis_.checked({"XREADGROUP", "GROUP", RunKeys::kGroup, o_.consumer, "COUNT", "16", "STREAMS",
                              keys_.experience, pending_from_});
    const Reply entries = r.at(0).at(1);
    if (entries.size() == 0) {
      pending_phase_ = false;
      if (counters_.redelivered + counters_.missing > 0) {
        spdlog::info("cloud: took {} pending entries of the last session ({} trimmed before they were read)",
                     counters_.redelivered, counters_.missing);
      }
      return;
    }
    for (size_t i = 0; i < entries.size(); ++i) {
      const Reply e = entries.at(i);
      pending_from_ = std::string(e.at(0).str());
      const Reply fields = e.at(1);
      if (fields.is_nil() || fields.size() < 2) {
        ++counters_.missing;  // trimmed by MAXLEN while pending
        refused_ids_.push_back(pending_from_);
        continue;
      }
      take(pending_from_, fields.at(1).str(), true);
    }
  } else {
    redis_.set_timeout(std::max(milliseconds(3000), block + milliseconds(1000)));
    Reply r = redis_.command({"XREADGROUP", "GROUP", RunKeys::kGroup, o_.consumer, "COUNT", "8", "BLOCK",
                              std::to_string(std::max<int64_t>(1, block.count())), "STREAMS", keys_.experience, ">"});
    if (r.is_error()) {
      if (r.str().substr(0, 7) == "NOGROUP") {  // the broker lost the stream (restarted without its data)
        spdlog::warn("cloud: the experience stream is gone from the broker; creating it again");
        redis_.checked({"XGROUP", "CREATE", keys_.experience, RunKeys::kGroup, "0", "MKSTREAM"});
        return;
      }
      throw BrokerError(fmt::format("XREADGROUP: {}", std::string(r.str())));
    }
    const Reply entries = r.at(0).at(1);
    for (size_t i = 0; i < entries.size(); ++i) {
      const Reply e = entries.at(i);
      const Reply fields = e.at(1);
      const std::string id(e.at(0).str());
      last_read_ = id;
      if (fields.size() < 2) {
        ++counters_.refused[static_cast<size_t>(Refusal::kMalformed)];
        refused_ids_.push_back(id);
        continue;
      }
      take(id, fields.at(1).str(), false);
    }
  }
  ack(refused_ids_);
}

void CloudLink::publish_read(bool force) {
  const auto now = Clock::now();
  if (last_read_.empty() || (!force && now - read_at_ < milliseconds(250))) return;
  read_at_ = now;
  redis_.checked({"SET", keys_.read, last_read_, "PX", "5000"});
}

void CloudLink::ack(std::vector<std::string>& ids) {
  while (!ids.empty()) {
    const size_t n = std::min<size_t>(ids.size(), 512);
    std::vector<std::string_view> args = {"XACK", keys_.experience, RunKeys::kGroup};
    for (size_t i = 0; i < n; ++i) args.push_back(ids[i]);
    redis_.checked(args);
    counters_.acked += static_cast<int64_t>(n);
    for (size_t i = 0; i < n; ++i) held_.erase(ids[i]);
    ids.erase(ids.begin(), ids.begin() + static_cast<std::ptrdiff_t>(n));
  }
}

std::optional<edgecloud::ExperienceChunk> CloudLink::pop(milliseconds timeout) {
  if (ready_.empty()) {
    if (!ensure_connected()) {
      std::this_thread::sleep_for(timeout);
      return std::nullopt;
    }
    try {
      flush_publish();
      publish_read();
      read(timeout);
    } catch (const BrokerError& e) {
      lost_connection(e);
    }
  }
  if (ready_.empty()) return std::nullopt;
  popped_.push_back(std::move(ready_.front().first));
  edgecloud::ExperienceChunk c = std::move(ready_.front().second);
  ready_.pop_front();
  uint64_t& ingested = ingested_[fmt::format("{}/{}", c.edge, c.epoch)];
  ingested = std::max(ingested, c.seq);
  return c;
}

void CloudLink::commit() {
  if (popped_.empty() || !ensure_connected()) return;
  try {
    ack(popped_);
    publish_read();
  } catch (const BrokerError& e) {
    lost_connection(e);
  }
}

void CloudLink::publish(edgecloud::PolicySnapshot snapshot) {
  unpublished_ = std::move(snapshot);
  if (!ensure_connected()) return;
  try {
    flush_publish();
    publish_read();
  } catch (const BrokerError& e) {
    lost_connection(e);
  }
}

bool CloudLink::flush(milliseconds limit) {
  const auto until = Clock::now() + limit;
  while (unpublished_) {
    if (ensure_connected()) {
      try {
        flush_publish();
      } catch (const BrokerError& e) {
        lost_connection(e);
      }
    }
    if (!unpublished_ || Clock::now() >= until) break;
    std::this_thread::sleep_for(milliseconds(100));
  }
  return !unpublished_;
}

void CloudLink::flush_publish() {
  if (!unpublished_) return;
  const std::string bytes = encode_policy(*unpublished_, o_.run);
  // "V", or "V final" for the run's last actor (a change the edges see even
  // when V is the version they already fly).
  const std::string version = std::to_string(unpublished_->version) + (unpublished_->final ? " final" : "");
  redis_.checked({"MULTI"});
  redis_.checked({"SET", keys_.actor, bytes});
  redis_.checked({"SET", keys_.actor_version, version});
  redis_.checked({"PUBLISH", keys_.actor_notify, version});
  // The run is over: no edge waits for the cloud to read any more.
  if (unpublished_->final) redis_.checked({"DEL", keys_.read});
  Reply r = redis_.checked({"EXEC"});
  if (r.is_nil()) throw BrokerError("EXEC of the actor's publication was aborted");
  for (size_t i = 0; i < r.size(); ++i) {
    if (r.at(i).is_error()) throw BrokerError(fmt::format("publishing the actor: {}", std::string(r.at(i).str())));
  }
  if (unpublished_->final) last_read_.clear();  // and it stays deleted
  published_ = std::move(unpublished_);
  unpublished_.reset();
}

}  // namespace coadm::edgecloud
