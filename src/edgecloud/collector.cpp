#include "edgecloud/collector.hpp"

#include <algorithm>
#include <cmath>

#include "core/error.hpp"
#include "rl/predict/record.hpp"

namespace coadm::edgecloud {

using namespace coadm::rl;  // the learners, pools, items and configs the roles compose

Collector::Collector(const sim::WorldConfig& world, const CollectorConfig& cfg,
                     ExperienceSink& sink, PolicySource& source)
    : cfg_(cfg), sink_(sink), source_(source), env_(world, cfg.num_envs, cfg.seed, cfg.threads),
      rng_(cfg.seed ^ 0x9e3779b97f4a7c15ull) {
  const sim::ObsLayout& ol = env_.world(0).layout();
  layout_.n = env_.n_uav();
  const int L = cfg.predictor.on ? cfg.predictor.embedding_dim : 0;
  layout_.obs_dim = env_.obs_dim() + L;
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
  target_obstacles_ = obstacles_ = world.scenario.obstacles;
  if (cfg.curriculum_start >= 0) {
    obstacles_ = curriculum_obstacles_at(cfg, target_obstacles_, cfg.step0);
    env_.set_obstacle_count(obstacles_);
  }
  env_.reset();
  if (cfg.predictor.on) {
    COADM_CHECK(cfg.predictor.embedding_dim >= 0 && cfg.predictor.horizon >= 1, "collector predictor settings");
    histories_.assign(rows, predict::GraphHistory(predict::graph_shape(world, cfg.predictor.window),
                                                  predict::graph_scale(world)));
    flights_.resize(rows);
    flight_first_.assign(rows, 0);
    batch_row_.assign(rows, -1);
    embedding_.assign(rows * static_cast<size_t>(L), 0.0f);
    obs_aug_.assign(rows * static_cast<size_t>(layout_.obs_dim), 0.0f);
    final_obs_aug_.assign(rows * static_cast<size_t>(layout_.obs_dim), 0.0f);
    goal_dist_.assign(rows, 0.0);
    next_alive_.assign(rows, 0.0f);
    for (int m = 0; m < cfg.num_envs; ++m) {
      for (int i = 0; i < layout_.n; ++i) push_frame(static_cast<size_t>(m * layout_.n + i), env_.world(m).observation(i).view);
    }
  }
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

double epsilon_at(const CollectorConfig& c, int64_t k) {
  if (c.epsilon_decay_steps <= 0) return c.epsilon_final;
  const double f = std::min(1.0, static_cast<double>(k) / static_cast<double>(c.epsilon_decay_steps));
  return c.epsilon_start + (c.epsilon_final - c.epsilon_start) * f;
}

int curriculum_obstacles_at(const CollectorConfig& c, int target, int64_t k) {
  if (c.curriculum_start < 0) return target;
  const double f = c.curriculum_steps > 0
                       ? std::min(1.0, static_cast<double>(k) / static_cast<double>(c.curriculum_steps))
                       : 1.0;
  return static_cast<int>(std::lround(c.curriculum_start + (target - c.curriculum_start) * f));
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
  if (cfg_.follow_learner_clock && snap->env_steps >= 0) {
    // The schedules count the whole run's world decisions, as the learner saw them.
    clock_offset_ = std::max(clock_offset_, snap->env_steps / env_.num_envs() - (cfg_.step0 + env_steps_));
  }
  if (snap->final) {
    finished_ = true;
    return false;
  }
  ActorModel m = ActorModel::from_bundle(Bundle::parse(snap->actor_bytes, "policy snapshot"),
                                         "policy snapshot");
  if (m.shape().obs_dim != layout_.obs_dim || m.shape().n_agents < layout_.n ||
      m.shape().hidden != layout_.hidden) {
    throw UserError("policy snapshot does not fit this edge's worlds (obs " +
                    std::to_string(m.shape().obs_dim) + " vs " + std::to_string(layout_.obs_dim) + ")");
  }
  if (cfg_.predictor.on) {
    const predict::GraphShape want = histories_.front().shape();
    if (!m.predictor || m.predictor->model.shape().graph != want ||
        m.predictor->model.shape().horizon != cfg_.predictor.horizon ||
        m.predictor->embedding_dim() != cfg_.predictor.embedding_dim) {
      throw UserError("policy snapshot does not carry the prediction network this edge was "
                      "configured for (window, horizon, embedding)");
    }
    if (!batch_ || m.predictor->model.shape() != model_->predictor->model.shape()) {
      batch_.emplace(m.predictor->model.shape());
    }
  }
  m.version = snap->version;
  model_ = std::make_unique<ActorModel>(std::move(m));
  return true;
}

void Collector::push_frame(size_t row, const sim::LocalView& view) {
  predict::GraphHistory& h = histories_[row];
  h.push(view);
  flights_[row].push_back(h.latest());
}

void Collector::send_frames(size_t row, bool flight_over) {
  std::vector<predict::GraphFrame>& f = flights_[row];
  int& first = flight_first_[row];
  const int H = cfg_.predictor.horizon, T = cfg_.predictor.window;
  const int size = static_cast<int>(f.size());
  if (size - H > first) {  // windows with a known target
    if (flight_over) {
      chunk_.graph_segments.push_back({std::move(f), first});
    } else {
      chunk_.graph_segments.push_back({f, first});
    }
  }
  if (flight_over) {
    f.clear();
    first = 0;
    return;
  }
  // Keep what the next windows need: their history and their targets' frames.
  const int next = std::max(first, size - H);
  const int keep_from = std::max(0, next - (T - 1));
  f.erase(f.begin(), f.begin() + keep_from);
  first = next - keep_from;
}

void Collector::end_flight(size_t row) {
  send_frames(row, true);
  histories_[row].reset();
}

void Collector::predict_all(std::span<const float> flying) {
  const size_t rows = flying.size();
  const size_t L = static_cast<size_t>(cfg_.predictor.embedding_dim);
  batch_->clear();
  for (size_t r = 0; r < rows; ++r) {
    batch_row_[r] = flying[r] != 0.0f && histories_[r].frames() > 0 ? batch_->add(histories_[r]) : -1;
  }
  batch_->run(model_->predictor->model);
  if (L > 0) {
    const int n = layout_.n;
    for (size_t r = 0; r < rows; ++r) {
      float* e = embedding_.data() + r * L;
      if (batch_row_[r] < 0) {
        std::fill_n(e, L, 0.0f);
        continue;
      }
      const auto emb = batch_->embedding(batch_row_[r], static_cast<int>(r % static_cast<size_t>(n)));
      std::copy(emb.begin(), emb.end(), e);
    }
  }
  predicted_ = true;
}

void Collector::augment_obs() {
  const size_t rows = alive_.size(), od = static_cast<size_t>(env_.obs_dim()),
               L = static_cast<size_t>(cfg_.predictor.embedding_dim), wide = od + L;
  const auto obs = env_.obs();
  for (size_t r = 0; r < rows; ++r) {
    std::copy_n(obs.begin() + static_cast<std::ptrdiff_t>(r * od), od, obs_aug_.begin() + static_cast<std::ptrdiff_t>(r * wide));
    std::copy_n(embedding_.begin() + static_cast<std::ptrdiff_t>(r * L), L,
                obs_aug_.begin() + static_cast<std::ptrdiff_t>(r * wide + od));
  }
}

bool Collector::flush() {
  for (size_t r = 0; r < flights_.size(); ++r) {
    if (!flights_[r].empty()) send_frames(r, false);
  }
  chunk_.policy_version = policy_version();
  chunk_.env_steps = steps_in_chunk_ * env_.num_envs();  // world decisions
  const bool ok = sink_.push(std::move(chunk_));
  chunk_ = ExperienceChunk{};
  steps_in_chunk_ = 0;
  return ok;
}

bool Collector::step() {
  if (finished_ || (!model_ && !refresh_policy(true))) return false;
  if (++since_poll_ >= cfg_.poll_every) {
    since_poll_ = 0;
    refresh_policy(false);
    if (finished_) return false;
  }
  const int M = env_.num_envs(), n = layout_.n;
  const size_t od = static_cast<size_t>(layout_.obs_dim), sd = static_cast<size_t>(layout_.state_dim),
               H = static_cast<size_t>(layout_.hidden), A = sim::kActionDim;
  const bool predictor = cfg_.predictor.on;
  const bool wide = predictor && cfg_.predictor.embedding_dim > 0;
  const bool reward_from_prediction = predictor && cfg_.predictor.reward_blend != 0.0;
  if (predictor && !predicted_) predict_all(alive_);
  if (wide) augment_obs();
  const std::span<const float> obs = wide ? std::span<const float>(obs_aug_) : env_.obs();
  // Keep the GRU state before acting (stored with the item), then act.
  hidden_before_.assign(hidden_.begin(), hidden_.end());
  const int64_t k = schedule_step();
  const bool demo = layout_.expert && k < cfg_.demo_steps;
  const bool random = !demo && k < cfg_.random_steps;
  const bool q_head = model_->shape().q_actions > 0;
  if (q_head) {
    // Epsilon-greedy over the discrete table; the warm-up draws rows uniformly.
    model_->act(obs, agents_, hidden_, action_, demo ? nullptr : &rng_, random ? 1.0 : epsilon_at(cfg_, k));
  } else {
    model_->act(obs, agents_, hidden_, action_, random || demo || !cfg_.sample ? nullptr : &rng_);
  }
  if (layout_.expert) label_expert();
  if (demo) {
    std::copy(expert_.begin(), expert_.end(), action_.begin());
    std::fill(expert_episode_.begin(), expert_episode_.end(), 1);
  } else if (random && !q_head) {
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
  if (const double sigma = random || q_head ? 0.0 : noise_at(k); sigma > 0) {
    for (float& a : action_) a = std::clamp(a + static_cast<float>(rng_.normal(0.0, sigma)), -1.0f, 1.0f);
  }
  for (int m = 0; m < M; ++m) {
    for (int i = 0; i < n; ++i) {
      const size_t r = static_cast<size_t>(m * n + i);
      if (alive_[r] == 0.0f) std::fill_n(action_.begin() + static_cast<std::ptrdiff_t>(r * A), A, 0.0f);
    }
    const auto mo = static_cast<size_t>(m);
    builders_[mo].add_decision(obs.subspan(mo * n * od, n * od), env_.state().subspan(mo * sd, sd),
                               std::span<const float>(alive_).subspan(mo * n, static_cast<size_t>(n)),
                               std::span<const float>(hidden_before_).subspan(mo * n * H, n * H),
                               std::span<const float>(action_).subspan(mo * n * A, n * A), chunk_.items,
                               layout_.expert ? std::span<const float>(expert_).subspan(mo * n * A, n * A)
                                              : std::span<const float>());
  }
  if (reward_from_prediction) {
    for (int m = 0; m < M; ++m) {
      const sim::World& w = env_.world(m);
      for (int i = 0; i < n; ++i) {
        goal_dist_[static_cast<size_t>(m * n + i)] = (w.final_goal(i) - w.state().pos[static_cast<size_t>(i)]).norm();
      }
    }
  }
  if (cfg_.curriculum_start >= 0) {
    // Worlds that end during this step generate their next scenario at the curriculum's count.
    const int count = curriculum_obstacles_at(cfg_, target_obstacles_, k + 1);
    if (count != obstacles_) env_.set_obstacle_count(obstacles_ = count);
  }
  env_.step(action_);
  ++env_steps_;
  ++steps_in_chunk_;
  const auto done = env_.done();
  std::span<const float> reward = env_.reward();
  std::span<const float> final_obs = env_.final_obs();
  if (predictor) {
    // Frames of the new state: a UAV still flying adds one to its flight; a
    // flight that ended goes to the learner; a world that ended starts its
    // next episode's histories. Then one batch through the predictor.
    const size_t owd = static_cast<size_t>(env_.obs_dim()), L = static_cast<size_t>(cfg_.predictor.embedding_dim);
    for (int m = 0; m < M; ++m) {
      const auto mo = static_cast<size_t>(m);
      const bool ended = env_.ended()[mo] != 0;
      for (int i = 0; i < n; ++i) {
        const size_t r = mo * n + static_cast<size_t>(i);
        if (ended && wide) {
          // A time-out bootstraps from the final observation: it carries the last embedding.
          std::copy_n(env_.final_obs().begin() + static_cast<std::ptrdiff_t>(r * owd), owd,
                      final_obs_aug_.begin() + static_cast<std::ptrdiff_t>(r * od));
          std::copy_n(embedding_.begin() + static_cast<std::ptrdiff_t>(r * L), L,
                      final_obs_aug_.begin() + static_cast<std::ptrdiff_t>(r * od + owd));
        }
        if (ended || done[r]) {
          if (alive_[r] != 0.0f || !flights_[r].empty()) end_flight(r);
        } else {
          push_frame(r, env_.world(m).observation(i).view);
        }
      }
      if (ended) {
        for (int i = 0; i < n; ++i) push_frame(mo * n + static_cast<size_t>(i), env_.world(m).observation(i).view);
      }
    }
    // Predictions for those who fly the next decision (alive_ still says who
    // flew this one: the outcomes below need it).
    for (int m = 0; m < M; ++m) {
      const bool ended = env_.ended()[static_cast<size_t>(m)] != 0;
      for (int i = 0; i < n; ++i) {
        const size_t r = static_cast<size_t>(m * n + i);
        next_alive_[r] = ended || !done[r] ? 1.0f : 0.0f;
      }
    }
    predict_all(next_alive_);
    if (reward_from_prediction) {
      reward_.assign(reward.begin(), reward.end());
      const predict::GraphScale& scale = model_->predictor->scale;
      for (int m = 0; m < M; ++m) {
        if (env_.ended()[static_cast<size_t>(m)] != 0) continue;  // no frame after the last decision
        const sim::World& w = env_.world(m);
        for (int i = 0; i < n; ++i) {
          const size_t r = static_cast<size_t>(m * n + i);
          if (alive_[r] == 0.0f || done[r] || batch_row_[r] < 0) continue;
          const double pred = predict::predicted_dense_reward(w, i, histories_[r].latest(),
                                                              batch_->prediction(batch_row_[r]), scale,
                                                              goal_dist_[r], cfg_.predictor.horizon);
          reward_[r] += static_cast<float>(cfg_.predictor.reward_blend * (pred - predict::actual_dense_reward(w, i)));
        }
      }
      reward = reward_;
    }
    if (wide) final_obs = final_obs_aug_;
  }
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
    builders_[mo].add_outcome(reward.subspan(mo * n, static_cast<size_t>(n)), env_.team_reward()[mo],
                              env_.danger().subspan(mo * n, static_cast<size_t>(n)), terminal, ended,
                              ended ? final_obs.subspan(mo * n * od, n * od) : std::span<const float>(),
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

}  // namespace coadm::edgecloud

namespace coadm::edgecloud {

CollectorConfig collection_config(const TrainConfig& cfg) {
  CollectorConfig cc;
  cc.num_envs = 1;
  cc.threads = cfg.threads;
  cc.random_steps = cfg.random_steps;
  cc.demo_steps = cfg.demo_steps;
  cc.expert_share = cfg.expert_share;
  cc.expert_share_decay_steps = cfg.expert_share_decay_steps;
  cc.noise = cfg.network_noise;
  cc.sample = cfg.policy_sampling;
  cc.noise_decay_steps = cfg.noise_decay_steps;
  cc.epsilon_start = cfg.epsilon_start;
  cc.epsilon_final = cfg.epsilon_final;
  cc.epsilon_decay_steps = cfg.epsilon_decay_steps;
  cc.hidden = cfg.rnn_hidden_dim;
  cc.burn_in = cfg.burn_in;
  cc.length = cfg.sequence_length;
  cc.curriculum_start = cfg.curriculum_obstacles;
  cc.curriculum_steps = cfg.curriculum_steps;
  if (cfg.predictor) {
    cc.predictor.on = true;
    cc.predictor.window = cfg.predictor_window;
    cc.predictor.horizon = cfg.predictor_horizon;
    cc.predictor.embedding_dim = cfg.predictor_embedding ? cfg.predictor_lstm_hidden : 0;
    cc.predictor.reward_blend = predict::reward_blend_weight(
        predict::reward_mode_from_string(cfg.predictor_reward), cfg.predictor_reward_blend);
  }
  return cc;
}

CollectorConfig for_worlds(CollectorConfig c, int num_envs, int64_t env_steps) {
  const int64_t M = std::max(1, num_envs);
  c.num_envs = static_cast<int>(M);
  c.step0 = env_steps / M;
  c.random_steps /= M;
  c.demo_steps /= M;
  c.expert_share_decay_steps /= M;
  c.noise_decay_steps /= M;
  c.epsilon_decay_steps /= M;
  c.curriculum_steps /= M;
  return c;
}

}  // namespace coadm::edgecloud
