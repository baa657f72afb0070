// The distributed protocol's messages (schema: src/dist/wire.proto) to and
// from the transport's C++ types. Decoding is where the cloud's validation
// lives: nothing that fails it reaches the replay. Protobuf stays in wire.cpp.
//
// An experience message is refused, with a reason, when it is
//   oversized    more than kMaxMessageBytes
//   malformed    not a parseable Experience
//   protocol     protocol != kProtocolVersion
//   run          for another run
//   edge         an edge id that is not 1 to 64 letters, digits, '_', '.' or '-'
//                (what edges.csv and the logs can hold), or one the broker does
//                not know (no status yet)
//   shape        no epoch or sequence number; item count, item size, key size, danger flags, episodes or
//                graph frames of other sizes than this run's; counts out of
//                their bounds (negative; loss frames above items x length;
//                world decisions above max_env_steps; UAV decisions above
//                world decisions x UAVs; episodes above world decisions; an
//                episode's UAV counts outside [0, UAVs])
//   non-finite   a NaN or Inf in a payload, key, graph frame or episode
//   range        a finite value outside its range: with the run's layout, in
//                every item the recurrent state and actions outside [-1, 1],
//                flags other than 0 or 1, observation and state features
//                beyond kMaxFeature (the observation clips them to 5), rewards
//                beyond the run's reward_bound; always, keys, graph features
//                and episode times or returns beyond generous physical bounds
//                (finite but absurd values, e.g. 1e30, would otherwise reach
//                the input normalizer and the critics)
// The checks run in that order; the first one failed is the reason.
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <string_view>
#include <variant>

#include "edgecloud/collector.hpp"
#include "edgecloud/transport.hpp"

namespace coadm::edgecloud {

inline constexpr uint32_t kProtocolVersion = 3;  // 3: experience carries the edge's epoch and seq (exactly once)
inline constexpr size_t kMaxMessageBytes = size_t{64} << 20;

enum class Refusal { kOversized, kMalformed, kProtocol, kRun, kEdge, kShape, kNonFinite, kRange };
inline constexpr int kNumRefusals = 8;
const char* to_string(Refusal r);

// An edge id: 1 to kMaxEdgeIdChars letters, digits, '_', '.' or '-'.
inline constexpr size_t kMaxEdgeIdChars = 64;
bool valid_edge_id(std::string_view id);

struct Refused {
  Refusal reason;
  std::string detail;  // what was wrong, for the log
};

// The sizes every experience message of a run must have.
struct ExperienceShape {
  std::string run;
  size_t item_size = 0, key_dim = 0;
  int graph_nodes = 0;  // nodes of a graph frame (0: the run has no prediction network)
  // Bounds of the counts (0: not checked): UAVs per world, loss frames per
  // item, world decisions per message.
  int n_uav = 0, length = 0;
  int64_t max_env_steps = 0;
  // Value ranges of the items' fields (layout.n == 0: only the generic bounds).
  rl::SequenceLayout layout{};
  double reward_bound = 0;  // |reward| and |team reward| per decision (reward_bound(world))
};

// Features of the observation and the global state are clipped to at most 5
// in magnitude (sim/observation.cpp); a message beyond this bound is forged.
inline constexpr float kMaxFeature = 10.0f;

// The largest reward one decision can pay a UAV (or the team) under these
// weights, with room: 10 x every weighted term's weight (each term is at most
// a few units) plus every one-off bonus and penalty, times two.
double reward_bound(const sim::RewardConfig& r, int n_uav);

// seq: the message's number within the edge's epoch (from 1); epoch: the edge
// process's incarnation (nonzero).
std::string encode_experience(const edgecloud::ExperienceChunk& chunk, const std::string& run, uint64_t seq,
                              uint64_t epoch = 1);
using Decoded = std::variant<edgecloud::ExperienceChunk, Refused>;
Decoded decode_experience(std::string_view bytes, const ExperienceShape& shape,
                          const std::function<bool(const std::string&)>& known_edge);

// Policy messages; decode throws UserError (named origin) on anything invalid.
std::string encode_policy(const edgecloud::PolicySnapshot& snap, const std::string& run);
edgecloud::PolicySnapshot decode_policy(std::string_view bytes, const std::string& run);

// What an edge needs to collect for a run (published by the cloud).
struct RunSpec {
  std::string run, algo = "coadm";
  std::string uav = "multirotor";   // name or YAML text (uav_is_yaml)
  bool uav_is_yaml = false;
  std::string scenario = "forest";  // name or YAML text (scenario_is_yaml)
  bool scenario_is_yaml = false;
  int obstacles = -1;
  uint64_t seed = 1;
  edgecloud::CollectorConfig collection;   // one world, schedules in world decisions (collection_config)
  std::string expert = "none";
  size_t item_size = 0, key_dim = 0;
  int n_uav = 0, obs_dim = 0;
  size_t stream_maxlen = 256;  // messages the experience stream keeps (XADD MAXLEN ~)
  size_t backlog_limit = 4;    // an edge pauses collecting while this many of its messages wait unread
};
std::string encode_spec(const RunSpec& spec);
RunSpec decode_spec(std::string_view bytes, const std::string& run);

struct EdgeStatus {
  std::string edge;
  int worlds = 0;
  int64_t env_steps = 0;
  double steps_per_s = 0;
  uint64_t policy_version = 0;
  int64_t sent = 0, buffered = 0, dropped = 0, reconnects = 0;
  double unix_time_s = 0;
};
std::string encode_status(const EdgeStatus& s);
EdgeStatus decode_status(std::string_view bytes);  // throws UserError

}  // namespace coadm::edgecloud
