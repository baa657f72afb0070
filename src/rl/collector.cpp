#include "rl/collector.hpp"

#include <algorithm>

#include "core/error.hpp"

namespace coadm::rl {

Collector::Collector(const sim::WorldConfig& world, const CollectorConfig& cfg,
                     ExperienceSink& sink, PolicySource& source)
    : cfg_(cfg), sink_(sink), source_(source), env_(world, cfg.num_envs, cfg.seed, cfg.threads),
      rng_(cfg.seed ^ 0x9e3779b97f4a7c15ull) {
  const sim::ObsLayout& ol = env_.world(0).layout();
  layout_.n = env_.n_uav();
  layout_.obs_dim = env_.obs_dim();
  layout_.state_dim = env_.state_dim();
  layout_.hidden = cfg.hidden;
  layout_.burn_in = cfg.burn_in;
  layout_.length = cfg.length;
  layout_.ray_offset = ol.ray_offset;
  layout_.rays = ol.rays;
  builders_.assign(static_cast<size_t>(cfg.num_envs), SequenceBuilder(layout_));
  const size_t rows = static_cast<size_t>(cfg.num_envs * layout_.n);
  agents_.resize(rows);
  for (size_t r = 0; r < rows; ++r) agents_[r] = static_cast<int>(r % static_cast<size_t>(layout_.n));
  hidden_.assign(rows * static_cast<size_t>(cfg.hidden), 0.0f);
  action_.assign(rows * sim::kActionDim, 0.0f);
  alive_.assign(rows, 1.0f);
  final_alive_.assign(static_cast<size_t>(layout_.n), 0.0f);
  env_.reset();
}

Collector::~Collector() = default;

bool Collector::refresh_policy(bool wait) {
  std::optional<PolicySnapshot> snap =
      wait ? source_.wait_first() : source_.latest(model_ ? model_->version : 0);
  if (!snap) return !wait;
  ActorModel m = ActorModel::from_bundle(Bundle::parse(snap->actor_bytes, "policy snapshot"),
                                         "policy snapshot");
  if (m.shape().obs_dim != layout_.obs_dim || m.shape().n_agents < layout_.n ||
      m.shape().hidden != layout_.hidden) {
    throw UserError("policy snapshot does not fit this edge's worlds (obs " +
                    std::to_string(m.shape().obs_dim) + " vs " + std::to_string(layout_.obs_dim) + ")");
  }
  m.version = snap->version;
  model_ = std::make_unique<ActorModel>(std::move(m));
  return true;
}

bool Collector::flush() {
  chunk_.policy_version = policy_version();
  chunk_.env_steps = steps_in_chunk_ * env_.num_envs();  // world decisions
  const bool ok = sink_.push(std::move(chunk_));
  chunk_ = ExperienceChunk{};
  steps_in_chunk_ = 0;
  return ok;
}

bool Collector::step() {
  if (!model_ && !refresh_policy(true)) return false;
  if (++since_poll_ >= cfg_.poll_every) {
    since_poll_ = 0;
    refresh_policy(false);
  }
  const int M = env_.num_envs(), n = layout_.n;
  const size_t od = static_cast<size_t>(layout_.obs_dim), sd = static_cast<size_t>(layout_.state_dim),
               H = static_cast<size_t>(layout_.hidden), A = sim::kActionDim;
  // Keep the GRU state before acting (stored with the item), then act.
  hidden_before_.assign(hidden_.begin(), hidden_.end());
  const bool random = env_steps_ < cfg_.random_steps;
  model_->act(env_.obs(), agents_, hidden_, action_, random ? nullptr : &rng_);
  if (random) {
    for (float& a : action_) a = static_cast<float>(rng_.uniform(-cfg_.random_scale, cfg_.random_scale));
  }
  for (int m = 0; m < M; ++m) {
    for (int i = 0; i < n; ++i) {
      const size_t r = static_cast<size_t>(m * n + i);
      if (alive_[r] == 0.0f) std::fill_n(action_.begin() + static_cast<std::ptrdiff_t>(r * A), A, 0.0f);
    }
    const auto mo = static_cast<size_t>(m);
    builders_[mo].add_decision(env_.obs().subspan(mo * n * od, n * od), env_.state().subspan(mo * sd, sd),
                               std::span<const float>(alive_).subspan(mo * n, static_cast<size_t>(n)),
                               std::span<const float>(hidden_before_).subspan(mo * n * H, n * H),
                               std::span<const float>(action_).subspan(mo * n * A, n * A), chunk_.items);
  }
  env_.step(action_);
  ++env_steps_;
  ++steps_in_chunk_;
  const auto done = env_.done();
  for (int m = 0; m < M; ++m) {
    const auto mo = static_cast<size_t>(m);
    chunk_.uav_decisions += static_cast<int64_t>(
        std::count(alive_.begin() + static_cast<std::ptrdiff_t>(mo * n), alive_.begin() + static_cast<std::ptrdiff_t>(mo * n + n), 1.0f));
    const bool ended = env_.ended()[mo] != 0;
    bool all_stopped = true;
    for (int i = 0; i < n; ++i) all_stopped = all_stopped && done[mo * n + i];
    // Terminal: no UAV flies any more (success or crashes). A time-out ends
    // the episode with UAVs still flying: not terminal, it bootstraps.
    const bool terminal = all_stopped;
    for (int i = 0; i < n; ++i) final_alive_[static_cast<size_t>(i)] = done[mo * n + i] ? 0.0f : 1.0f;
    builders_[mo].add_outcome(env_.reward().subspan(mo * n, static_cast<size_t>(n)),
                              env_.danger().subspan(mo * n, static_cast<size_t>(n)), terminal, ended,
                              ended ? env_.final_obs().subspan(mo * n * od, n * od) : std::span<const float>(),
                              ended ? env_.final_state().subspan(mo * sd, sd) : std::span<const float>(),
                              final_alive_, chunk_.items);
    for (int i = 0; i < n; ++i) {
      const size_t r = mo * n + static_cast<size_t>(i);
      if (ended) {
        alive_[r] = 1.0f;
        std::fill_n(hidden_.begin() + static_cast<std::ptrdiff_t>(r * H), H, 0.0f);
      } else {
        alive_[r] = done[r] ? 0.0f : 1.0f;
      }
    }
  }
  for (const sim::EpisodeSummary& e : env_.finished()) chunk_.episodes.push_back(e);
  if (steps_in_chunk_ >= cfg_.chunk_steps) return flush();  // chunk_steps VecEnv steps
  return true;
}

void Collector::run(const std::atomic<bool>& stop) {
  while (!stop.load(std::memory_order_relaxed)) {
    if (!step()) return;
  }
}

}  // namespace coadm::rl
