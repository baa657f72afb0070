#include "edgecloud/wire.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <optional>

#include "core/error.hpp"
#include "wire.pb.h"  // generated from dist/wire.proto

namespace coadm::edgecloud {

namespace {

template <class Range>
bool all_finite(const Range& r) {
  return std::all_of(r.begin(), r.end(), [](auto x) { return std::isfinite(x); });
}

template <class Field>
void put_floats(Field* f, const std::vector<float>& v) {
  f->Reserve(static_cast<int>(v.size()));
  f->Add(v.begin(), v.end());
}

Refused refuse(Refusal r, std::string detail) { return Refused{r, std::move(detail)}; }

}  // namespace

const char* to_string(Refusal r) {
  switch (r) {
    case Refusal::kOversized: return "oversized";
    case Refusal::kMalformed: return "malformed";
    case Refusal::kProtocol: return "protocol";
    case Refusal::kRun: return "run";
    case Refusal::kEdge: return "edge";
    case Refusal::kShape: return "shape";
    case Refusal::kNonFinite: return "non-finite";
    case Refusal::kRange: return "range";
  }
  return "?";
}

std::string encode_experience(const edgecloud::ExperienceChunk& c, const std::string& run, uint64_t seq,
                              uint64_t epoch) {
  wire::Experience m;
  m.set_protocol(kProtocolVersion);
  m.set_run(run);
  m.set_edge(c.edge);
  m.set_seq(seq);
  m.set_policy_version(c.policy_version);
  m.set_env_steps(c.env_steps);
  m.set_uav_decisions(c.uav_decisions);
  m.set_item_count(static_cast<uint32_t>(c.items.count));
  m.set_item_size(static_cast<uint32_t>(c.items.count ? c.items.payload.size() / c.items.count : 0));
  m.set_key_dim(static_cast<uint32_t>(c.items.count ? c.items.keys.size() / c.items.count : 0));
  put_floats(m.mutable_payload(), c.items.payload);
  put_floats(m.mutable_keys(), c.items.keys);
  m.set_danger(std::string(c.items.danger.begin(), c.items.danger.end()));
  m.set_loss_frames(c.items.loss_frames);
  for (size_t j = 0; j < c.episodes.size(); ++j) {
    const sim::EpisodeSummary& e = c.episodes[j];
    wire::Episode* w = m.add_episodes();
    w->set_env(e.env);
    w->set_scenario_seed(e.scenario_seed);
    w->set_end(static_cast<int32_t>(e.end));
    w->set_time_s(e.time_s);
    w->set_return_mean(e.return_mean);
    w->set_uavs_done(e.uavs_done);
    w->set_uavs_crashed(e.uavs_crashed);
    for (int x : e.crashes) w->add_crashes(x);
    w->set_numerical_failures(e.numerical_failures);
    w->set_by_expert(j < c.by_expert.size() && c.by_expert[j]);
  }
  for (const edgecloud::GraphSegment& g : c.graph_segments) {
    wire::GraphSegment* ws = m.add_graph_segments();
    ws->set_first(g.first);
    for (const rl::predict::GraphFrame& f : g.frames) {
      wire::GraphFrame* wf = ws->add_frames();
      put_floats(wf->mutable_x(), f.x);
      put_floats(wf->mutable_mask(), f.mask);
      put_floats(wf->mutable_adj(), f.adj);
      wf->mutable_ids()->Add(f.ids.begin(), f.ids.end());
      for (const Eigen::Vector3d& p : f.pos) {
        for (int k = 0; k < 3; ++k) wf->add_pos(p[k]);
      }
      for (const Eigen::Vector3d& v : f.vel) {
        for (int k = 0; k < 3; ++k) wf->add_vel(v[k]);
      }
      wf->set_time_s(f.time_s);
    }
  }
  m.set_dropped_messages(c.dropped_messages);
  m.set_epoch(epoch);
  return m.SerializeAsString();
}

double reward_bound(const sim::RewardConfig& r, int n_uav) {
  const double weights = std::abs(r.w_speed) + std::abs(r.w_angular) + std::abs(r.w_obstacle) +
                         std::abs(r.w_formation) + std::abs(r.w_progress) + r.time_penalty + r.w_team_formation +
                         r.w_team_conflict * n_uav;
  const double once = std::abs(r.goal_bonus) + r.crash_penalty + r.team_arrival_bonus + r.team_crash_penalty * n_uav;
  return 2.0 * (10.0 * weights + once) + 1.0;
}

namespace {

// Generic bounds of what no world of the configs' ranges produces.
constexpr double kMaxKey = 1e5;        // ray ranges [m] (sensing range at most kMaxObstacleM)
constexpr double kMaxGraph = 1e6;      // graph features, positions [m], velocities [m/s]
constexpr double kMaxTime = 1e7;       // episode times [s]
constexpr double kMaxReturn = 1e12;    // mean episode returns

template <class R>
bool within(const R& r, double bound) {
  return std::all_of(r.begin(), r.end(), [bound](auto x) { return std::abs(static_cast<double>(x)) <= bound; });
}

// The first item field outside its range, or nothing.
std::optional<std::string> item_out_of_range(const wire::Experience& m, const ExperienceShape& s) {
  const rl::SequenceLayout& L = s.layout;
  const auto& p = m.payload();
  const size_t n = static_cast<size_t>(L.n), a = static_cast<size_t>(L.action_dim);
  const auto check = [&](size_t begin, size_t count, float lo, float hi, const char* what,
                         size_t item) -> std::optional<std::string> {
    for (size_t k = begin; k < begin + count; ++k) {
      if (!(p[static_cast<int>(k)] >= lo && p[static_cast<int>(k)] <= hi)) {
        return fmt::format("item {}: {} {} outside [{}, {}]", item, what, p[static_cast<int>(k)], lo, hi);
      }
    }
    return std::nullopt;
  };
  const auto flags = [&](size_t begin, size_t count, const char* what, size_t item) -> std::optional<std::string> {
    for (size_t k = begin; k < begin + count; ++k) {
      const float v = p[static_cast<int>(k)];
      if (v != 0.0f && v != 1.0f) return fmt::format("item {}: {} flag {} (0 or 1)", item, what, v);
    }
    return std::nullopt;
  };
  const float rb = static_cast<float>(s.reward_bound > 0 ? s.reward_bound : 1e9);
  constexpr float kUnit = 1.0f + 1e-4f;  // tanh and clipped actions, float rounding
  for (size_t i = 0; i < m.item_count(); ++i) {
    const size_t base = i * L.size();
    if (auto e = check(base, L.h0_size(), -kUnit, kUnit, "recurrent state", i)) return e;
    for (int f = 0; f < L.frames(); ++f) {
      const size_t fb = base + L.frame_begin(f);
      std::optional<std::string> e;
      if ((e = check(fb + L.obs_off(), n * static_cast<size_t>(L.obs_dim), -kMaxFeature, kMaxFeature, "observation feature", i)) ||
          (e = check(fb + L.state_off(), static_cast<size_t>(L.state_dim), -kMaxFeature, kMaxFeature, "state feature", i)) ||
          (e = check(fb + L.action_off(), n * a, -kUnit, kUnit, "action", i)) ||
          (e = check(fb + L.reward_off(), n, -rb, rb, "reward", i)) || (e = flags(fb + L.alive_off(), n, "alive", i)) ||
          (e = flags(fb + L.frame_ok_off(), 3, "frame/step/terminal", i)) ||
          (e = check(fb + L.team_off(), 1, -rb, rb, "team reward", i)) ||
          (L.expert && (e = check(fb + L.expert_off(), n * a, -kUnit, kUnit, "expert action", i)))) {
        return e;
      }
    }
  }
  return std::nullopt;
}

}  // namespace

bool valid_edge_id(std::string_view id) {
  if (id.empty() || id.size() > kMaxEdgeIdChars) return false;
  for (char c : id) {
    const bool ok = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_' ||
                    c == '.' || c == '-';
    if (!ok) return false;
  }
  return true;
}

Decoded decode_experience(std::string_view bytes, const ExperienceShape& shape,
                          const std::function<bool(const std::string&)>& known_edge) {
  if (bytes.size() > kMaxMessageBytes) {
    return refuse(Refusal::kOversized, fmt::format("{} bytes, at most {}", bytes.size(), kMaxMessageBytes));
  }
  wire::Experience m;
  if (!m.ParseFromArray(bytes.data(), static_cast<int>(bytes.size()))) {
    return refuse(Refusal::kMalformed, fmt::format("{} bytes that are no Experience message", bytes.size()));
  }
  if (m.protocol() != kProtocolVersion) {
    return refuse(Refusal::kProtocol, fmt::format("protocol {}, this cloud speaks {}", m.protocol(), kProtocolVersion));
  }
  if (m.run() != shape.run) return refuse(Refusal::kRun, fmt::format("run '{}', this cloud learns '{}'", m.run(), shape.run));
  if (!valid_edge_id(m.edge())) {
    return refuse(Refusal::kEdge, fmt::format("edge id '{}'{} is not 1 to {} letters, digits, '_', '.' or '-'",
                                              m.edge().substr(0, kMaxEdgeIdChars),
                                              m.edge().size() > kMaxEdgeIdChars ? fmt::format("... ({} bytes)", m.edge().size()) : "",
                                              kMaxEdgeIdChars));
  }
  if (!known_edge(m.edge())) {
    return refuse(Refusal::kEdge, fmt::format("edge '{}' has not registered with the broker", m.edge()));
  }
  if (m.epoch() == 0 || m.seq() == 0) {
    return refuse(Refusal::kShape, "a message without its edge's epoch or sequence number");
  }
  const size_t n = m.item_count();
  if (m.item_size() != shape.item_size || m.key_dim() != shape.key_dim ||
      static_cast<size_t>(m.payload_size()) != n * shape.item_size ||
      static_cast<size_t>(m.keys_size()) != n * shape.key_dim || m.danger().size() != n) {
    return refuse(Refusal::kShape,
                  fmt::format("{} items of {} floats ({} keys), payload {}, keys {}, danger {}; this run's "
                              "items have {} floats and {} keys",
                              n, m.item_size(), m.key_dim(), m.payload_size(), m.keys_size(), m.danger().size(),
                              shape.item_size, shape.key_dim));
  }
  if (m.env_steps() < 0 || m.uav_decisions() < 0 || m.loss_frames() < 0 || m.dropped_messages() < 0) {
    return refuse(Refusal::kShape, "negative counts");
  }
  const int64_t uavs = shape.n_uav;
  if ((shape.length > 0 && m.loss_frames() > static_cast<int64_t>(n) * shape.length) ||
      (shape.max_env_steps > 0 && m.env_steps() > shape.max_env_steps) ||
      (uavs > 0 && m.uav_decisions() > m.env_steps() * uavs) || m.episodes_size() > m.env_steps()) {
    return refuse(Refusal::kShape, fmt::format("counts out of bounds: {} world decisions, {} UAV decisions, {} loss "
                                               "frames, {} episodes for {} items",
                                               m.env_steps(), m.uav_decisions(), m.loss_frames(), m.episodes_size(), n));
  }
  auto uav_count = [&](int64_t x) { return x >= 0 && (uavs == 0 || x <= uavs); };
  for (const wire::Episode& e : m.episodes()) {
    if (e.crashes_size() != sim::kNumCrashCauses || e.end() < 0 ||
        e.end() > static_cast<int>(sim::EpisodeEnd::kStopped)) {
      return refuse(Refusal::kShape, "an episode summary of another layout");
    }
    bool ok = uav_count(e.uavs_done()) && uav_count(e.uavs_crashed()) && uav_count(e.numerical_failures()) &&
              uav_count(static_cast<int64_t>(e.uavs_done()) + e.uavs_crashed());
    for (int c : e.crashes()) ok = ok && uav_count(c);
    if (!ok) return refuse(Refusal::kShape, "an episode summary with UAV counts out of bounds");
  }
  const size_t N = static_cast<size_t>(shape.graph_nodes);
  if (N == 0 && m.graph_segments_size() > 0) return refuse(Refusal::kShape, "graph frames for a run without a predictor");
  for (const wire::GraphSegment& g : m.graph_segments()) {
    if (g.first() < 0 || g.first() > g.frames_size()) return refuse(Refusal::kShape, "a graph segment's first frame out of range");
    for (const wire::GraphFrame& f : g.frames()) {
      if (static_cast<size_t>(f.x_size()) != N * rl::predict::NodeFeature::kSize ||
          static_cast<size_t>(f.mask_size()) != N || static_cast<size_t>(f.adj_size()) != N * N ||
          static_cast<size_t>(f.ids_size()) != N || static_cast<size_t>(f.pos_size()) != 3 * N ||
          static_cast<size_t>(f.vel_size()) != 3 * N) {
        return refuse(Refusal::kShape, fmt::format("a graph frame of another size (this run's has {} nodes)", N));
      }
    }
  }
  if (!all_finite(m.payload()) || !all_finite(m.keys())) return refuse(Refusal::kNonFinite, "NaN or Inf in the items");
  for (const wire::Episode& e : m.episodes()) {
    if (!std::isfinite(e.time_s()) || !std::isfinite(e.return_mean())) {
      return refuse(Refusal::kNonFinite, "NaN or Inf in an episode summary");
    }
  }
  for (const wire::GraphSegment& g : m.graph_segments()) {
    for (const wire::GraphFrame& f : g.frames()) {
      if (!all_finite(f.x()) || !all_finite(f.mask()) || !all_finite(f.adj()) || !all_finite(f.pos()) ||
          !all_finite(f.vel()) || !std::isfinite(f.time_s())) {
        return refuse(Refusal::kNonFinite, "NaN or Inf in a graph frame");
      }
    }
  }
  if (!within(m.keys(), kMaxKey)) return refuse(Refusal::kRange, fmt::format("a key beyond {}", kMaxKey));
  for (const wire::Episode& e : m.episodes()) {
    if (e.time_s() < 0 || e.time_s() > kMaxTime || std::abs(e.return_mean()) > kMaxReturn) {
      return refuse(Refusal::kRange, fmt::format("an episode of {} s with mean return {}", e.time_s(), e.return_mean()));
    }
  }
  for (const wire::GraphSegment& g : m.graph_segments()) {
    for (const wire::GraphFrame& f : g.frames()) {
      if (!within(f.x(), kMaxGraph) || !within(f.adj(), kMaxGraph) || !within(f.pos(), kMaxGraph) ||
          !within(f.vel(), kMaxGraph) || !within(f.mask(), 1.0) || f.time_s() < 0 || f.time_s() > kMaxTime) {
        return refuse(Refusal::kRange, "a graph frame with values beyond their bounds");
      }
    }
  }
  // The counts the learner's budget and schedules follow come from the items
  // themselves, not from the edge's word: world decisions are the loss frames
  // the items carry (each decision is one item's loss frame exactly once; the
  // few still in an edge's builders come with its next message), UAV
  // decisions the UAVs flying in them.
  int64_t derived_decisions = -1, derived_uav_decisions = 0;
  if (shape.layout.n > 0) {
    const rl::SequenceLayout& L = shape.layout;
    if (L.size() != shape.item_size) return refuse(Refusal::kShape, "items of another layout");
    if (auto why = item_out_of_range(m, shape)) return refuse(Refusal::kRange, *why);
    derived_decisions = 0;
    for (size_t i = 0; i < n; ++i) {
      for (int f = L.burn_in; f < L.burn_in + L.length; ++f) {
        const size_t fb = i * L.size() + L.frame_begin(f);
        if (m.payload(static_cast<int>(fb + L.step_ok_off())) == 0.0f) continue;
        ++derived_decisions;
        for (int u = 0; u < L.n; ++u) {
          derived_uav_decisions += m.payload(static_cast<int>(fb + L.alive_off() + static_cast<size_t>(u))) != 0.0f;
        }
      }
    }
    if (m.loss_frames() != derived_decisions) {
      return refuse(Refusal::kShape, fmt::format("the message counts {} loss frames; its items hold {}",
                                                 m.loss_frames(), derived_decisions));
    }
  } else if (!within(m.payload(), 1e9)) {
    return refuse(Refusal::kRange, "an item value beyond 1e9");
  }

  edgecloud::ExperienceChunk c;
  c.edge = m.edge();
  c.epoch = m.epoch();
  c.seq = m.seq();
  c.policy_version = m.policy_version();
  c.env_steps = derived_decisions >= 0 ? derived_decisions : m.env_steps();
  c.uav_decisions = derived_decisions >= 0 ? derived_uav_decisions : m.uav_decisions();
  c.items.count = n;
  c.items.payload.assign(m.payload().begin(), m.payload().end());
  c.items.keys.assign(m.keys().begin(), m.keys().end());
  c.items.danger.assign(m.danger().begin(), m.danger().end());
  for (uint8_t& d : c.items.danger) d = d != 0;
  c.items.loss_frames = m.loss_frames();
  for (const wire::Episode& w : m.episodes()) {
    sim::EpisodeSummary e;
    e.env = w.env();
    e.scenario_seed = w.scenario_seed();
    e.end = static_cast<sim::EpisodeEnd>(w.end());
    e.time_s = w.time_s();
    e.return_mean = w.return_mean();
    e.uavs_done = w.uavs_done();
    e.uavs_crashed = w.uavs_crashed();
    std::copy(w.crashes().begin(), w.crashes().end(), e.crashes.begin());
    e.numerical_failures = w.numerical_failures();
    c.episodes.push_back(e);
    c.by_expert.push_back(w.by_expert() ? 1 : 0);
  }
  for (const wire::GraphSegment& ws : m.graph_segments()) {
    edgecloud::GraphSegment g;
    g.first = ws.first();
    for (const wire::GraphFrame& wf : ws.frames()) {
      rl::predict::GraphFrame f;
      f.x.assign(wf.x().begin(), wf.x().end());
      f.mask.assign(wf.mask().begin(), wf.mask().end());
      f.adj.assign(wf.adj().begin(), wf.adj().end());
      f.ids.assign(wf.ids().begin(), wf.ids().end());
      for (size_t i = 0; i < N; ++i) {
        f.pos.emplace_back(wf.pos(static_cast<int>(3 * i)), wf.pos(static_cast<int>(3 * i + 1)), wf.pos(static_cast<int>(3 * i + 2)));
        f.vel.emplace_back(wf.vel(static_cast<int>(3 * i)), wf.vel(static_cast<int>(3 * i + 1)), wf.vel(static_cast<int>(3 * i + 2)));
      }
      f.time_s = wf.time_s();
      g.frames.push_back(std::move(f));
    }
    c.graph_segments.push_back(std::move(g));
  }
  c.dropped_messages = m.dropped_messages();
  return c;
}

std::string encode_policy(const edgecloud::PolicySnapshot& snap, const std::string& run) {
  wire::Policy m;
  m.set_protocol(kProtocolVersion);
  m.set_run(run);
  m.set_version(snap.version);
  m.set_env_steps(snap.env_steps);
  m.set_actor(snap.actor_bytes);
  m.set_final(snap.final);
  return m.SerializeAsString();
}

edgecloud::PolicySnapshot decode_policy(std::string_view bytes, const std::string& run) {
  wire::Policy m;
  if (bytes.size() > kMaxMessageBytes || !m.ParseFromArray(bytes.data(), static_cast<int>(bytes.size()))) {
    throw UserError(fmt::format("run {}: the broker's actor is no Policy message ({} bytes)", run, bytes.size()));
  }
  if (m.protocol() != kProtocolVersion) {
    throw UserError(fmt::format("run {}: the cloud speaks protocol {}, this edge {} (run the same coadm "
                                "version on both)", run, m.protocol(), kProtocolVersion));
  }
  if (m.run() != run) throw UserError(fmt::format("the broker's actor is for run '{}', not '{}'", m.run(), run));
  edgecloud::PolicySnapshot s;
  s.version = m.version();
  s.env_steps = m.env_steps();
  s.actor_bytes = m.actor();
  s.final = m.final();
  return s;
}

std::string encode_spec(const RunSpec& r) {
  wire::RunSpec m;
  m.set_protocol(kProtocolVersion);
  m.set_run(r.run);
  m.set_algo(r.algo);
  m.set_uav(r.uav);
  m.set_uav_is_yaml(r.uav_is_yaml);
  m.set_scenario(r.scenario);
  m.set_scenario_is_yaml(r.scenario_is_yaml);
  m.set_obstacles(r.obstacles);
  m.set_seed(r.seed);
  const edgecloud::CollectorConfig& c = r.collection;
  wire::Collection* w = m.mutable_collection();
  w->set_random_steps(c.random_steps);
  w->set_demo_steps(c.demo_steps);
  w->set_expert_share(c.expert_share);
  w->set_expert_share_decay_steps(c.expert_share_decay_steps);
  w->set_noise(c.noise);
  w->set_sample(c.sample);
  w->set_noise_decay_steps(c.noise_decay_steps);
  w->set_epsilon_start(c.epsilon_start);
  w->set_epsilon_final(c.epsilon_final);
  w->set_epsilon_decay_steps(c.epsilon_decay_steps);
  w->set_expert(r.expert);
  w->set_hidden(c.hidden);
  w->set_burn_in(c.burn_in);
  w->set_length(c.length);
  w->set_predictor(c.predictor.on);
  w->set_predictor_window(c.predictor.window);
  w->set_predictor_horizon(c.predictor.horizon);
  w->set_predictor_embedding_dim(c.predictor.embedding_dim);
  w->set_predictor_reward_blend(c.predictor.reward_blend);
  w->set_chunk_steps(c.chunk_steps);
  w->set_poll_every(c.poll_every);
  w->set_curriculum_start(c.curriculum_start);
  w->set_curriculum_steps(c.curriculum_steps);
  m.set_item_size(static_cast<uint32_t>(r.item_size));
  m.set_key_dim(static_cast<uint32_t>(r.key_dim));
  m.set_n_uav(r.n_uav);
  m.set_obs_dim(r.obs_dim);
  m.set_stream_maxlen(static_cast<uint32_t>(r.stream_maxlen));
  m.set_backlog_limit(static_cast<uint32_t>(r.backlog_limit));
  return m.SerializeAsString();
}

RunSpec decode_spec(std::string_view bytes, const std::string& run) {
  wire::RunSpec m;
  if (bytes.size() > kMaxMessageBytes || !m.ParseFromArray(bytes.data(), static_cast<int>(bytes.size()))) {
    throw UserError(fmt::format("run {}: the broker's run spec is no RunSpec message", run));
  }
  if (m.protocol() != kProtocolVersion) {
    throw UserError(fmt::format("run {}: the cloud speaks protocol {}, this edge {} (run the same coadm "
                                "version on both)", run, m.protocol(), kProtocolVersion));
  }
  if (m.run() != run) throw UserError(fmt::format("the broker's run spec is for run '{}', not '{}'", m.run(), run));
  RunSpec r;
  r.run = m.run();
  r.algo = m.algo();
  r.uav = m.uav();
  r.uav_is_yaml = m.uav_is_yaml();
  r.scenario = m.scenario();
  r.scenario_is_yaml = m.scenario_is_yaml();
  r.obstacles = m.obstacles();
  r.seed = m.seed();
  const wire::Collection& w = m.collection();
  edgecloud::CollectorConfig& c = r.collection;
  c.num_envs = 1;
  c.random_steps = w.random_steps();
  c.demo_steps = w.demo_steps();
  c.expert_share = w.expert_share();
  c.expert_share_decay_steps = w.expert_share_decay_steps();
  c.noise = w.noise();
  c.sample = w.sample();
  c.noise_decay_steps = w.noise_decay_steps();
  c.epsilon_start = w.epsilon_start();
  c.epsilon_final = w.epsilon_final();
  c.epsilon_decay_steps = w.epsilon_decay_steps();
  r.expert = w.expert();
  c.hidden = w.hidden();
  c.burn_in = w.burn_in();
  c.length = w.length();
  c.predictor.on = w.predictor();
  c.predictor.window = w.predictor_window();
  c.predictor.horizon = w.predictor_horizon();
  c.predictor.embedding_dim = w.predictor_embedding_dim();
  c.predictor.reward_blend = w.predictor_reward_blend();
  c.chunk_steps = w.chunk_steps();
  c.poll_every = w.poll_every();
  c.curriculum_start = w.curriculum_start();
  c.curriculum_steps = w.curriculum_steps();
  if (c.hidden <= 0 || c.length <= 0 || c.burn_in < 0 || c.chunk_steps <= 0 || c.poll_every <= 0) {
    throw UserError(fmt::format("run {}: the broker's run spec has invalid collection sizes", run));
  }
  if (c.curriculum_start < -1 || c.curriculum_start > 100000 || c.curriculum_steps < 0) {
    throw UserError(fmt::format("run {}: the broker's run spec has an invalid curriculum ({} obstacles over {} steps)",
                                run, c.curriculum_start, c.curriculum_steps));
  }
  r.item_size = m.item_size();
  r.key_dim = m.key_dim();
  r.n_uav = m.n_uav();
  r.obs_dim = m.obs_dim();
  r.stream_maxlen = std::max<uint32_t>(1, m.stream_maxlen());
  r.backlog_limit = std::max<uint32_t>(1, m.backlog_limit());
  return r;
}

std::string encode_status(const EdgeStatus& s) {
  wire::EdgeStatus m;
  m.set_protocol(kProtocolVersion);
  m.set_edge(s.edge);
  m.set_worlds(s.worlds);
  m.set_env_steps(s.env_steps);
  m.set_steps_per_s(s.steps_per_s);
  m.set_policy_version(s.policy_version);
  m.set_sent(s.sent);
  m.set_buffered(s.buffered);
  m.set_dropped(s.dropped);
  m.set_reconnects(s.reconnects);
  m.set_unix_time_s(s.unix_time_s);
  return m.SerializeAsString();
}

EdgeStatus decode_status(std::string_view bytes) {
  wire::EdgeStatus m;
  if (!m.ParseFromArray(bytes.data(), static_cast<int>(bytes.size())) || m.protocol() != kProtocolVersion) {
    throw UserError("an edge status that is no EdgeStatus message of this protocol");
  }
  if (!valid_edge_id(m.edge())) throw UserError("an edge status whose edge id is not 1 to 64 letters, digits, '_', '.' or '-'");
  EdgeStatus s;
  s.edge = m.edge();
  s.worlds = m.worlds();
  s.env_steps = m.env_steps();
  s.steps_per_s = m.steps_per_s();
  s.policy_version = m.policy_version();
  s.sent = m.sent();
  s.buffered = m.buffered();
  s.dropped = m.dropped();
  s.reconnects = m.reconnects();
  s.unix_time_s = m.unix_time_s();
  return s;
}

}  // namespace coadm::edgecloud
