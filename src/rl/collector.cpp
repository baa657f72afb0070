#include "rl/collector.hpp"

#include <algorithm>
#include <cmath>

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
  layout_.expert = static_cast<bool>(cfg.make_expert);
  builders_.assign(static_cast<size_t>(cfg.num_envs), SequenceBuilder(layout_));
  const size_t rows = static_cast<size_t>(cfg.num_envs * layout_.n);
  agents_.resize(rows);
  for (size_t r = 0; r < rows; ++r) agents_[r] = static_cast<int>(r % static_cast<size_t>(layout_.n));
  hidden_.assign(rows * static_cast<size_t>(cfg.hidden), 0.0f);
  action_.assign(rows * sim::kActionDim, 0.0f);
  alive_.assign(rows, 1.0f);
  final_alive_.assign(static_cast<size_t>(layout_.n), 0.0f);
  env_.reset();
  if (layout_.expert) {
    experts_.resize(static_cast<size_t>(cfg.num_envs));
    for (int m = 0; m < cfg.num_envs; ++m) {
      auto& e = experts_[static_cast<size_t>(m)];
      e = cfg.make_expert();
      COADM_CHECK(e != nullptr, "Collector: the expert factory returned nothing");
      e->configure(env_.world(m).policy_spec());
      expert_rec_size_ = e->recurrent_size();
    }
    expert_.assign(rows * sim::kActionDim, 0.0f);
    expert_rec_.assign(rows * static_cast<size_t>(expert_rec_size_), 0.0f);
    expert_episode_.assign(static_cast<size_t>(cfg.num_envs), 0);
    for (int m = 0; m < cfg.num_envs; ++m) {
      reset_expert(m);
      expert_episode_[static_cast<size_t>(m)] = rng_.uniform(0.0, 1.0) < expert_share_at(cfg.step0);
    }
  }
}

double Collector::noise_at(int64_t k) const {
  if (cfg_.noise <= 0) return 0.0;
  if (cfg_.noise_decay_steps <= 0) return cfg_.noise;
  return cfg_.noise * std::max(0.0, 1.0 - static_cast<double>(k) / static_cast<double>(cfg_.noise_decay_steps));
}

double Collector::expert_share_at(int64_t k) const {
  if (cfg_.expert_share <= 0) return 0.0;
  if (cfg_.expert_share_decay_steps <= 0) return cfg_.expert_share;
  return cfg_.expert_share *
         std::max(0.0, 1.0 - static_cast<double>(k) / static_cast<double>(cfg_.expert_share_decay_steps));
}

bool Collector::expert_flies(int m) const {
  return layout_.expert && expert_episode_[static_cast<size_t>(m)] != 0;
}

void Collector::reset_expert(int m) {
  const int n = layout_.n;
  const auto rs = static_cast<size_t>(expert_rec_size_);
  for (int i = 0; i < n; ++i) {
    const size_t r = static_cast<size_t>(m * n + i);
    experts_[static_cast<size_t>(m)]->reset(i, std::span<float>(expert_rec_.data() + r * rs, rs));
  }
}

void Collector::label_expert() {
  const int M = env_.num_envs(), n = layout_.n;
  const auto rs = static_cast<size_t>(expert_rec_size_);
  std::fill(expert_.begin(), expert_.end(), 0.0f);
  for (int m = 0; m < M; ++m) {
    const sim::World& w = env_.world(m);
    for (int i = 0; i < n; ++i) {
      const size_t r = static_cast<size_t>(m * n + i);
      if (alive_[r] == 0.0f) continue;
      std::span<float> a(expert_.data() + r * sim::kActionDim, sim::kActionDim);
      experts_[static_cast<size_t>(m)]->act(w.observation(i), std::span<float>(expert_rec_.data() + r * rs, rs), a);
      for (float& x : a) x = std::isfinite(x) ? std::clamp(x, -1.0f, 1.0f) : 0.0f;
    }
  }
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
  const int64_t k = cfg_.step0 + env_steps_;
  const bool demo = layout_.expert && k < cfg_.demo_steps;
  const bool random = !demo && k < cfg_.random_steps;
  model_->act(env_.obs(), agents_, hidden_, action_, random || demo || !cfg_.sample ? nullptr : &rng_);
  if (layout_.expert) label_expert();
  if (demo) {
    std::copy(expert_.begin(), expert_.end(), action_.begin());
    std::fill(expert_episode_.begin(), expert_episode_.end(), 1);
  } else if (random) {
    for (float& a : action_) a = static_cast<float>(rng_.uniform(-1.0, 1.0));
  }
  if (layout_.expert && !demo) {
    const size_t row = static_cast<size_t>(n) * sim::kActionDim;
    for (int m = 0; m < M; ++m) {
      if (!expert_flies(m)) continue;
      const auto first = expert_.begin() + static_cast<std::ptrdiff_t>(static_cast<size_t>(m) * row);
      std::copy(first, first + static_cast<std::ptrdiff_t>(row),
                action_.begin() + static_cast<std::ptrdiff_t>(static_cast<size_t>(m) * row));
    }
  }
  if (const double sigma = random ? 0.0 : noise_at(k); sigma > 0) {
    for (float& a : action_) a = std::clamp(a + static_cast<float>(rng_.normal(0.0, sigma)), -1.0f, 1.0f);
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
                               std::span<const float>(action_).subspan(mo * n * A, n * A), chunk_.items,
                               layout_.expert ? std::span<const float>(expert_).subspan(mo * n * A, n * A)
                                              : std::span<const float>());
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
    if (ended && layout_.expert) reset_expert(m);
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
  for (const sim::EpisodeSummary& e : env_.finished()) {
    chunk_.episodes.push_back(e);
    if (!layout_.expert) continue;
    // Who flew it, then who flies the world's next episode.
    char& by_expert = expert_episode_[static_cast<size_t>(e.env)];
    chunk_.by_expert.push_back(by_expert);  // one per episode: the layout keeps its expert
    by_expert = rng_.uniform(0.0, 1.0) < expert_share_at(k + 1);
  }
  if (steps_in_chunk_ >= cfg_.chunk_steps) return flush();  // chunk_steps VecEnv steps
  return true;
}

void Collector::run(const std::atomic<bool>& stop) {
  while (!stop.load(std::memory_order_relaxed)) {
    if (!step()) return;
  }
}

}  // namespace coadm::rl
