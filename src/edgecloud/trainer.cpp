#include "edgecloud/trainer.hpp"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <deque>
#include <exception>
#include <filesystem>
#include <fmt/format.h>
#include <fstream>
#include <iterator>
#include <malloc.h>
#include <map>
#include <cstdlib>
#include <cstring>
#include <mutex>
#include <optional>
#include <thread>

#include "core/error.hpp"
#include "core/csv_table.hpp"
#include "core/files.hpp"
#include "core/process.hpp"
#include "core/progress.hpp"
#include "metrics/metrics.hpp"
#include "edgecloud/checkpoint.hpp"
#include "edgecloud/collector.hpp"
#include "rl/learn/learner.hpp"
#include "rl/predict/online.hpp"
#include "rl/predict/predicted_reward.hpp"
#include "rl/predict/record.hpp"
#include "rl/replay/dual_replay.hpp"
#include "edgecloud/train_logs.hpp"
#include "edgecloud/transport.hpp"
#include "sim/rollout.hpp"
#include "sim/trajectory.hpp"

namespace coadm::edgecloud {

using namespace coadm::rl;  // the learners, pools, items and configs the roles compose

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

namespace {

constexpr uint64_t kValidationSeed0 = 1000001;

}  // namespace

SequenceLayout sequence_layout(const TrainConfig& c, const sim::WorldConfig& world) {
  sim::World w(world, 1);
  SequenceLayout L;
  L.n = w.n_uav();
  L.obs_dim = w.layout().size + (c.predictor && c.predictor_embedding ? c.predictor_lstm_hidden : 0);
  L.state_dim = w.layout().global_size;
  L.hidden = c.rnn_hidden_dim;
  L.burn_in = c.burn_in;
  L.length = c.sequence_length;
  L.ray_offset = w.layout().ray_offset;
  L.rays = w.layout().rays;
  L.expert = c.expert != "none";
  return L;
}

EvalResult evaluate_actor(const ActorModel& model, const sim::WorldConfig& world, int episodes,
                          uint64_t seed0) {
  EvalResult r;
  r.episodes = episodes;
  int uavs = 0, done = 0, crashed = 0;
  double ret = 0;
  std::vector<metrics::EpisodeMetrics> all;
  for (int e = 0; e < episodes; ++e) {
    sim::World w(world, seed0);
    sim::TrajectoryRecorder rec;
    w.set_observer(&rec);
    w.reset(seed0 + static_cast<uint64_t>(e));
    ActorPolicy policy(model);
    policy.configure(w.policy_spec());
    double episode_return = 0;
    sim::rollout(w, policy, INT64_MAX, [&](const sim::World& world_now) {
      for (float x : world_now.state().reward) episode_return += x;
    });
    all.push_back(metrics::compute_episode(rec.trajectory(w)));
    const metrics::EpisodeMetrics& m = all.back();
    uavs += m.n_uav;
    done += m.uavs_done;
    crashed += m.uavs_crashed;
    ret += episode_return / m.n_uav;
  }
  r.metrics = metrics::aggregate(all);
  r.success_rate = r.metrics.success_rate;
  r.uav_done_rate = static_cast<double>(done) / std::max(1, uavs);
  r.crash_rate = static_cast<double>(crashed) / std::max(1, uavs);
  r.return_mean = ret / episodes;
  return r;
}

namespace {

class Job {
 public:
  Job(const TrainRun& run, const std::atomic<bool>* interrupt)
      : run_(run), cfg_(run.cfg), interrupt_(interrupt), dir_(run.out_dir),
        layout_(sequence_layout(run.cfg, run.world)),
        replay_(replay_config(), layout_.size(), layout_.key_dim(), run.cfg.seed + 17),
        learner_(make_learner(learner_config(), layout_)),
        obs_norm_(static_cast<size_t>(layout_.obs_dim)),
        state_norm_(static_cast<size_t>(layout_.state_dim)),
        sequences_(std::max(1, cfg_.batch_size / cfg_.sequence_length)) {
    if (cfg_.predictor) {
      predict::PredictorShape shape =
          predict::predictor_shape(run.world, cfg_.predictor_window, cfg_.predictor_horizon);
      shape.gcn_hidden = cfg_.predictor_gcn_hidden;
      shape.lstm_hidden = cfg_.predictor_lstm_hidden;
      predictor_ = std::make_unique<predict::OnlinePredictor>(
          shape, predict::graph_scale(run.world), cfg_.predictor_learning_rate,
          static_cast<size_t>(cfg_.predictor_buffer), cfg_.seed + 29);
    }
  }

  TrainSummary run();

 private:
  ReplayConfig replay_config() const {
    ReplayConfig r;
    r.dual = cfg_.dual_pool;
    r.safe_capacity = std::max(1, cfg_.safety_buffer / cfg_.sequence_length);
    r.danger_capacity = std::max(1, cfg_.danger_buffer / cfg_.sequence_length);
    r.danger_share = cfg_.danger_share;
    if (cfg_.algo != "coadm") {
      // Eq. 10's recency and use factors are COADM's: plain PER or uniform for the baselines.
      r.eps0 = r.eps1 = 0.0;
      r.eps2 = 1.0;
    }
    if (!cfg_.prioritized_replay) r.alpha = 0.0;  // every priority 1: uniform sampling
    return r;
  }
  LearnerConfig learner_config() const {
    LearnerConfig l;
    l.algo = cfg_.algo;
    l.policy_noise = cfg_.policy_noise;
    l.noise_clip = cfg_.noise_clip;
    l.policy_delay = cfg_.policy_delay;
    l.action_l2 = cfg_.action_l2;
    l.actor_lr = cfg_.actor_learning_rate;
    l.critic_lr = cfg_.critic_learning_rate;
    l.alpha_lr = cfg_.alpha_learning_rate;
    l.gamma = cfg_.gamma;
    l.n_step = cfg_.n_step;
    l.tau = cfg_.net_update_rate;
    l.initial_alpha = cfg_.entropy;
    l.target_entropy = cfg_.target_entropy;
    l.reward_scale = cfg_.reward_scale;
    l.team_sum = cfg_.team_reward == "sum";
    l.credit_weight = cfg_.credit_weight;
    l.credit_rho = cfg_.credit_rho;
    l.grad_clip = cfg_.grad_clip;
    l.qmix_hidden = cfg_.qmix_hidden_dim;
    l.critic_width = cfg_.critic_hidden_dim;
    l.device = cfg_.device;
    l.threads = cfg_.learner_threads;
    l.seed = cfg_.seed;
    return l;
  }

  ActorModel current_actor() const {
    ActorModel m(learner_->actor_shape());
    learner_->export_actor(m);
    m.normalizer() = obs_norm_;
    m.airframe = sim::to_string(run_.world.airframe.type);
    m.algo = cfg_.algo;
    m.expert = cfg_.expert;
    m.version = learner_->updates();
    m.info = {{"env_steps", c_.env_steps}, {"episodes", c_.episodes}, {"updates", learner_->updates()},
              {"scenario", cfg_.scenario}, {"config", cfg_.source}};
    if (predictor_) {
      m.predictor = ActorPredictor{predictor_->model(), predictor_->scale(), cfg_.predictor_embedding};
      m.info["predictor_steps"] = predictor_->steps();
      m.info["predictor_reward"] = cfg_.predictor_reward;
    }
    return m;
  }
  // The actor with the exponential average of its weights (actor_ema), the
  // live actor's normalizer and prediction network.
  ActorModel ema_actor() const {
    ActorModel m = current_actor();
    m.set_parameters(ema_);
    m.info["weights"] = fmt::format("exponential average over updates, decay {}", cfg_.actor_ema);
    return m;
  }
  // ema <- d ema + (1 - d) theta after every update (the first one copies).
  void update_ema() {
    if (!ema_scratch_) ema_scratch_.emplace(learner_->actor_shape());
    learner_->export_actor(*ema_scratch_);
    const std::vector<float>& p = ema_scratch_->parameters();
    if (ema_.size() != p.size()) {
      ema_ = p;
      return;
    }
    const float d = static_cast<float>(cfg_.actor_ema);
    for (size_t i = 0; i < p.size(); ++i) ema_[i] = d * ema_[i] + (1.0f - d) * p[i];
  }
  void publish(bool final = false) {
    PolicySnapshot snap;
    snap.version = learner_->updates();
    snap.actor_bytes = current_actor().to_bundle().serialize();
    snap.env_steps = c_.env_steps;
    snap.final = final;
    publisher_.publish(std::move(snap));
  }
  void write_edges_rows(double wall_s);
  // "edges K (lag L)": edges heard from in the last 10 s, the largest policy lag among them.
  std::string edges_summary() const {
    const auto now = Clock::now();
    int live = 0;
    uint64_t lag = 0;
    for (const auto& [name, e] : edges_) {
      if (now - e.last_seen > std::chrono::seconds(10)) continue;
      ++live;
      lag = std::max(lag, learner_->updates() - std::min(learner_->updates(), e.policy_version));
    }
    return fmt::format("  edges {} (lag {})", live, lag);
  }
  void ingest(ExperienceChunk&& chunk);
  void learn_once();
  // The run's parts as the checkpoint holds them (loading: the pool too,
  // whatever save_replay says).
  CheckpointParts checkpoint_parts(bool loading);
  void write_checkpoint();
  void load_checkpoint();
  void write_log_row(double wall, double steps_rate, double upd_rate);
  void run_eval(double wall);
  // Learning-rate factor and behaviour-cloning settings of the next update
  // (schedules of TrainConfig).
  UpdateOptions update_options() const {
    UpdateOptions o;
    o.lr_scale = learning_rate_scale_at(cfg_, c_.env_steps);
    if (!layout_.expert) return o;
    const double f = cfg_.bc_decay_steps > 0
                         ? std::min(1.0, static_cast<double>(c_.env_steps) / static_cast<double>(cfg_.bc_decay_steps))
                         : 0.0;
    o.bc_weight = cfg_.bc_weight + (cfg_.bc_final_weight - cfg_.bc_weight) * f;
    o.bc_only = learner_->updates() < static_cast<uint64_t>(cfg_.bc_pretrain_updates);
    return o;
  }
  // The means over the recent training episodes (NaN before the first one ends).
  RecentEpisodes recent_means() const {
    RecentEpisodes m;
    for (const RecentEpisodes& r : recent_) {
      m.success += r.success;
      m.return_mean += r.return_mean;
      m.crashed += r.crashed;
      for (size_t c = 0; c < m.by_cause.size(); ++c) m.by_cause[c] += r.by_cause[c];
    }
    const double k = recent_.empty() ? std::nan("") : 1.0 / static_cast<double>(recent_.size());
    m.success *= k;
    m.return_mean *= k;
    m.crashed *= k;
    for (double& x : m.by_cause) x *= k;
    return m;
  }
  // The epsilon the collector's schedule has reached (value-based algorithms).
  double epsilon_now() const {
    CollectorConfig cc;
    cc.epsilon_start = cfg_.epsilon_start;
    cc.epsilon_final = cfg_.epsilon_final;
    cc.epsilon_decay_steps = cfg_.epsilon_decay_steps;
    return epsilon_at(cc, c_.env_steps);
  }
  // The curriculum's obstacle count of newly generated training scenarios now.
  int curriculum_obstacles() const {
    const CollectorConfig cc = for_worlds(collection_config(cfg_), cfg_.num_envs, 0);
    return curriculum_obstacles_at(cc, run_.world.scenario.obstacles, c_.env_steps / std::max(1, cfg_.num_envs));
  }
  double wall() const {
    return c_.wall_s + std::chrono::duration<double>(Clock::now() - start_).count();
  }

  const TrainRun& run_;
  const TrainConfig& cfg_;
  const std::atomic<bool>* interrupt_;
  fs::path dir_;
  SequenceLayout layout_;
  DualReplay replay_;
  std::unique_ptr<Learner> learner_;
  RunningNormalizer obs_norm_, state_norm_;
  InProcessTransport transport_{8};
  ExperienceSource& source_ = run_.source ? *run_.source : transport_;
  nlohmann::json transport_state_;  // the source's ingestion state of the last checkpoint
  PolicyPublisher& publisher_ = run_.publisher ? *run_.publisher : transport_;
  bool remote_ = run_.source != nullptr;
  // Every collecting edge seen: counters since the start of this session.
  struct EdgeStats {
    int64_t env_steps = 0, messages = 0, dropped = 0, logged_steps = 0;
    uint64_t policy_version = 0;
    Clock::time_point last_seen, logged_at;
  };
  std::map<std::string, EdgeStats> edges_;
  int sequences_;
  RunCounters c_;
  Clock::time_point start_ = Clock::now();
  uint64_t collected_version_ = 0;
  // Recent training episodes: success, return, crashed share, crashed shares by cause.
  std::deque<RecentEpisodes> recent_;
  UpdateStats last_{};
  UpdateOptions last_options_{};
  int64_t blowups_ = 0, dropped_items_ = 0;  // numerical blow-ups in worlds; non-finite items
  UpdateSums update_sums_;  // since the last log row
  // The prediction network (null when off) and its loss since the last log row.
  std::unique_ptr<predict::OnlinePredictor> predictor_;
  Rng predictor_rng_{cfg_.seed + 31};
  predict::PredictorStep last_predictor_{std::nan(""), std::nan("")};
  double pred_acc_ = 0, pred_cv_acc_ = 0;
  int pred_n_ = 0;
  std::vector<float> batch_, td_;
  // Exponential average of the actor's weights (empty when actor_ema is 0).
  std::vector<float> ema_;
  std::optional<ActorModel> ema_scratch_;
  TrainSummary summary_;
};

void Job::ingest(ExperienceChunk&& chunk) {
  {
    EdgeStats& e = edges_[chunk.edge];
    if (e.messages == 0) e.logged_at = Clock::now();
    e.env_steps += chunk.env_steps;
    ++e.messages;
    e.dropped = chunk.dropped_messages;
    e.policy_version = chunk.policy_version;
    e.last_seen = Clock::now();
  }
  c_.env_steps += chunk.env_steps;
  c_.uav_decisions += chunk.uav_decisions;
  collected_version_ = chunk.policy_version;
  const SequenceItems& it = chunk.items;
  const size_t P = layout_.size(), kd = layout_.key_dim();
  for (size_t k = 0; k < it.count; ++k) {
    const float* item = it.payload.data() + k * P;
    // Nothing non-finite reaches the normalizers or the pools.
    if (!std::all_of(item, item + P, [](float x) { return std::isfinite(x); }) ||
        !std::all_of(it.keys.data() + k * kd, it.keys.data() + (k + 1) * kd,
                     [](float x) { return std::isfinite(x); })) {
      ++dropped_items_;
      continue;
    }
    // Normalizer statistics from loss frames only: every decision counted once.
    for (int f = layout_.burn_in; f < layout_.burn_in + layout_.length; ++f) {
      const float* fr = item + layout_.frame_begin(f);
      if (fr[layout_.step_ok_off()] == 0.0f) continue;
      for (int i = 0; i < layout_.n; ++i) {
        if (fr[layout_.alive_off() + static_cast<size_t>(i)] == 0.0f) continue;
        obs_norm_.update(std::span<const float>(fr + layout_.obs_off() + static_cast<size_t>(i * layout_.obs_dim),
                                                static_cast<size_t>(layout_.obs_dim)));
      }
      state_norm_.update(std::span<const float>(fr + layout_.state_off(), static_cast<size_t>(layout_.state_dim)));
    }
    replay_.insert(std::span<const float>(item, P), std::span<const float>(it.keys.data() + k * kd, kd),
                   it.danger[k] != 0);
  }
  c_.collected += it.loss_frames;
  if (predictor_) {
    for (const GraphSegment& g : chunk.graph_segments) predictor_->add_episode(g.frames, g.first);
  }
  for (size_t j = 0; j < chunk.episodes.size(); ++j) {
    const sim::EpisodeSummary& e = chunk.episodes[j];
    ++c_.episodes;
    blowups_ += e.crashes[static_cast<size_t>(sim::CrashCause::kNumerical)];
    // The training success shows the learned actor: episodes the expert flew
    // count towards the budget only.
    if (j < chunk.by_expert.size() && chunk.by_expert[j]) continue;
    const double n = layout_.n;
    RecentEpisodes r;
    r.success = e.end == sim::EpisodeEnd::kSuccess ? 1.0 : 0.0;
    r.return_mean = e.return_mean;
    r.crashed = e.uavs_crashed / n;
    for (size_t c = 0; c < r.by_cause.size(); ++c) r.by_cause[c] = e.crashes[c + 1] / n;  // kNone left out
    recent_.push_back(r);
    if (recent_.size() > 100) recent_.pop_front();
  }
}

void Job::learn_once() {
  const SampledBatch b = replay_.sample(static_cast<size_t>(sequences_));
  const size_t P = layout_.size(), S = b.slot.size();
  batch_.resize(S * P);
  td_.assign(S, 0.0f);
  for (size_t s = 0; s < S; ++s) {
    const auto src = replay_.payload(b.pool[s], b.slot[s]);
    std::copy(src.begin(), src.end(), batch_.begin() + static_cast<std::ptrdiff_t>(s * P));
  }
  last_options_ = update_options();
  last_ = learner_->update(batch_, b.weight, obs_norm_, state_norm_, td_, last_options_);
  c_.sampled += static_cast<int64_t>(S) * layout_.length;
  if (!last_.skipped) {
    if (last_.td_valid) replay_.update_td(b, td_);
    update_sums_.add(last_);
    if (cfg_.actor_ema > 0) update_ema();
  }
  if (predictor_ && learner_->updates() % static_cast<uint64_t>(cfg_.predictor_every) == 0) {
    last_predictor_ = predictor_->update(cfg_.predictor_batch, predictor_rng_);
    if (std::isfinite(last_predictor_.loss)) {
      pred_acc_ += last_predictor_.loss;
      pred_cv_acc_ += last_predictor_.constant_velocity_loss;
      ++pred_n_;
    }
  }
  if (learner_->updates() % static_cast<uint64_t>(cfg_.publish_every) == 0) publish();
}

void Job::write_log_row(double wall_s, double steps_rate, double upd_rate) {
  TrainLogRow r;
  r.wall_s = wall_s;
  r.env_steps = c_.env_steps;
  r.episodes = c_.episodes;
  r.updates = learner_->updates();
  r.skipped = learner_->skipped();
  r.steps_per_s = steps_rate;
  r.updates_per_s = upd_rate;
  r.recent = recent_means();
  r.averaged = update_sums_.means();
  r.replay_safe = replay_.pool(PoolId::kSafe).size();
  r.replay_danger = replay_.pool(PoolId::kDanger).size();
  r.policy_lag = learner_->updates() - collected_version_;
  r.bc_weight = last_options_.bc_weight;
  r.blowups = blowups_;
  r.dropped_items = dropped_items_;
  r.predictor_loss = pred_n_ ? pred_acc_ / pred_n_ : std::nan("");
  r.predictor_cv_loss = pred_n_ ? pred_cv_acc_ / pred_n_ : std::nan("");
  r.predictor_windows = predictor_ ? static_cast<int64_t>(predictor_->samples().count) : 0;
  r.obstacles = curriculum_obstacles();
  std::ofstream(dir_ / "train_log.csv", std::ios::app) << train_log_table().row(r) << "\n";
  pred_acc_ = pred_cv_acc_ = 0;
  pred_n_ = 0;
  update_sums_ = {};
}

void Job::write_edges_rows(double wall_s) {
  std::ofstream f(dir_ / "edges.csv", std::ios::app);
  const auto now = Clock::now();
  for (auto& [name, e] : edges_) {
    const double dt = std::chrono::duration<double>(now - e.logged_at).count();
    EdgeLogRow r;
    r.wall_s = wall_s;
    r.env_steps = c_.env_steps;
    r.edge = name;
    r.edge_env_steps = e.env_steps;
    r.steps_per_s = static_cast<double>(e.env_steps - e.logged_steps) / std::max(1e-9, dt);
    r.messages = e.messages;
    r.policy_lag = learner_->updates() - std::min(learner_->updates(), e.policy_version);
    r.staleness_s = std::chrono::duration<double>(now - e.last_seen).count();
    r.dropped_messages = e.dropped;
    f << edges_table().row(r) << "\n";
    e.logged_steps = e.env_steps;
    e.logged_at = now;
  }
}

void Job::run_eval(double wall_s) {
  ActorModel actor = current_actor();
  EvalResult r = evaluate_actor(actor, run_.world, cfg_.eval_episodes, kValidationSeed0);
  r.env_steps = c_.env_steps;
  r.wall_s = wall_s;
  ++c_.evals;
  summary_.evals.push_back(r);
  // Model selection on the validation seeds: the best actor so far (live or
  // averaged) is kept beside the last one.
  auto keep_if_best = [&](ActorModel& a, const EvalResult& e) {
    if (e.success_rate > c_.best_success || (e.success_rate == c_.best_success && e.return_mean > c_.best_return)) {
      c_.best_success = e.success_rate;
      c_.best_return = e.return_mean;
      a.info["validation"] = {{"success_rate", e.success_rate}, {"return_mean", e.return_mean},
                              {"episodes", e.episodes}, {"wall_s", wall_s}};
      a.save(dir_ / "actor_best.pt");
    }
  };
  keep_if_best(actor, r);
  std::optional<EvalResult> ema;
  if (!ema_.empty()) {
    ActorModel averaged = ema_actor();
    ema = evaluate_actor(averaged, run_.world, cfg_.eval_episodes, kValidationSeed0);
    ema->env_steps = c_.env_steps;
    ema->wall_s = wall_s;
    summary_.ema_evals.push_back(*ema);
    keep_if_best(averaged, *ema);
  }
  const EvalLogRow row{wall_s, c_.env_steps, c_.episodes, learner_->updates(), &r, ema ? &*ema : nullptr};
  std::ofstream(dir_ / "eval.csv", std::ios::app) << eval_table().row(row) << "\n";
}

CheckpointParts Job::checkpoint_parts(bool loading) {
  CheckpointParts p;
  p.layout = layout_;
  p.airframe = sim::to_string(run_.world.airframe.type);
  p.counters = c_;
  p.counters.wall_s = wall();
  p.obs_norm = &obs_norm_;
  p.state_norm = &state_norm_;
  p.learner = learner_.get();
  p.predictor = predictor_.get();
  // A pool in the file is loaded whatever save_replay says now.
  p.replay = loading || cfg_.save_replay ? &replay_ : nullptr;
  p.actor_ema = cfg_.actor_ema > 0 ? &ema_ : nullptr;
  p.transport = &transport_state_;
  return p;
}

void Job::write_checkpoint() {
  transport_state_ = source_.ingestion_state();
  save_checkpoint(dir_ / "checkpoint.bin", checkpoint_parts(false));
  // Everything ingested is in the checkpoint now: a durable transport may forget it.
  source_.commit();
}

void Job::load_checkpoint() {
  CheckpointParts p = checkpoint_parts(true);
  c_ = edgecloud::load_checkpoint(dir_ / "checkpoint.bin", p);
  source_.restore_ingestion_state(transport_state_);
}

TrainSummary Job::run() {
  ensure_directory(dir_);
  // One trainer per run folder: a second one (or an experiment restarted
  // while its run still trains) would interleave the logs and checkpoints.
  const DirectoryLock lock(dir_, "training run");
  // A checkpoint half-written by a killed run: its temporary goes (the
  // checkpoint itself is the last complete one).
  if (const int stale = remove_stale_temporaries(dir_); stale > 0) {
    fmt::print(stderr, "train: removed {} temporary file(s) a killed run left in {}\n", stale, dir_.string());
  }
  const fs::path ckpt = dir_ / "checkpoint.bin";
  if (run_.resume) {
    if (!fs::exists(ckpt)) {
      throw UserError(ckpt.string() + ": no checkpoint to resume (start the run without --resume)");
    }
    load_checkpoint();
    cut_log(dir_ / "train_log.csv", train_log_table().header(), c_.env_steps);
    cut_log(dir_ / "eval.csv", eval_table().header(), c_.env_steps);
    cut_log(dir_ / "edges.csv", edges_table().header(), c_.env_steps);
  } else {
    if (fs::exists(ckpt)) {
      throw UserError(dir_.string() + " already holds a training run; pass --resume to continue it "
                      "or choose another --out");
    }
    // A finished run's actor without its checkpoint (a shipped model, or an
    // experiment's finished run): never overwritten by a new start.
    if (fs::exists(dir_ / "actor.pt")) {
      throw UserError(dir_.string() + " holds a trained actor (actor.pt) and no checkpoint to resume: a "
                      "finished run or a shipped model; choose another --out");
    }
    write_text_atomic(dir_ / "train_log.csv", train_log_table().header() + "\n");
    write_text_atomic(dir_ / "eval.csv", eval_table().header() + "\n");
    write_text_atomic(dir_ / "edges.csv", edges_table().header() + "\n");
    c_.next_eval = cfg_.eval_every;
  }
  nlohmann::json run_json = {{"description", run_.description}, {"algo", cfg_.algo},
                             {"method", method_name(cfg_)},
                             {"planner_in_training", cfg_.expert != "none"},
                             {"behaviour_cloning", cfg_.bc_weight > 0 || cfg_.bc_final_weight > 0 ||
                                                       cfg_.bc_pretrain_updates > 0},
                             {"curriculum", {{"obstacles_start", cfg_.curriculum_obstacles},
                                             {"steps", cfg_.curriculum_steps},
                                             {"obstacles_target", run_.world.scenario.obstacles}}},
                             {"team_reward_terms", {{"w_team_formation", run_.world.reward.w_team_formation},
                                                    {"w_team_conflict", run_.world.reward.w_team_conflict},
                                                    {"team_arrival_bonus", run_.world.reward.team_arrival_bonus},
                                                    {"team_crash_penalty", run_.world.reward.team_crash_penalty}}},
                             {"reward_weights", {{"w_speed", run_.world.reward.w_speed},
                                                 {"w_angular", run_.world.reward.w_angular},
                                                 {"w_obstacle", run_.world.reward.w_obstacle},
                                                 {"w_formation", run_.world.reward.w_formation},
                                                 {"w_progress", run_.world.reward.w_progress},
                                                 {"goal_bonus", run_.world.reward.goal_bonus},
                                                 {"crash_penalty", run_.world.reward.crash_penalty},
                                                 {"time_penalty", run_.world.reward.time_penalty}}},
                             {"progress_speed_frac", run_.world.reward.progress_speed_frac},
                             {"speed_term", run_.world.reward.speed_velocity ? "velocity" : "speed"},
                             {"optimal_speed_frac", run_.world.reward.optimal_speed_frac},
                             {"target_entropy", cfg_.target_entropy},
                             {"config", cfg_.source},
                             {"airframe", sim::to_string(run_.world.airframe.type)},
                             {"scenario", cfg_.scenario}, {"world", run_.world.source},
                             {"geofence_m", sim::geofence_half_width(run_.world.scenario)},
                             {"tree_height", run_.world.scenario.tree_height},
                             {"n_agents", layout_.n}, {"obs_dim", layout_.obs_dim},
                             {"state_dim", layout_.state_dim}, {"device", learner_->device()},
                             {"episodes", cfg_.episodes}, {"stepsize", cfg_.stepsize},
                             {"batch_transitions", cfg_.batch_size}, {"sequence_length", cfg_.sequence_length},
                             {"burn_in", cfg_.burn_in}, {"n_step", cfg_.n_step}, {"dual_pool", cfg_.dual_pool},
                             {"safety_buffer", cfg_.safety_buffer}, {"danger_buffer", cfg_.danger_buffer},
                             {"save_replay", cfg_.save_replay},
                             {"ablated", cfg_.ablated}, {"credit_weight", cfg_.credit_weight},
                             {"replay_ratio", cfg_.replay_ratio}, {"num_envs", cfg_.num_envs},
                             {"seed", cfg_.seed}, {"max_minutes", cfg_.max_minutes},
                             {"expert", cfg_.expert}, {"demo_steps", cfg_.demo_steps},
                             {"bc_weight", cfg_.bc_weight}, {"bc_final_weight", cfg_.bc_final_weight},
                             {"bc_decay_steps", cfg_.bc_decay_steps},
                             {"bc_pretrain_updates", cfg_.bc_pretrain_updates},
                             {"expert_share", cfg_.expert_share},
                             {"expert_share_decay_steps", cfg_.expert_share_decay_steps},
                             {"network_noise", cfg_.network_noise},
                             {"policy_sampling", cfg_.policy_sampling},
                             {"noise_decay_steps", cfg_.noise_decay_steps},
                             {"team_reward", cfg_.team_reward},
                             {"credit_weight", cfg_.credit_weight}, {"credit_rho", cfg_.credit_rho}, {"reward_scale", cfg_.reward_scale},
                             {"learning_starts", cfg_.learning_starts},
                             {"predictor", cfg_.predictor},
                             {"predictor_settings",
                              {{"window", cfg_.predictor_window}, {"horizon", cfg_.predictor_horizon},
                               {"gcn_hidden", cfg_.predictor_gcn_hidden},
                               {"lstm_hidden", cfg_.predictor_lstm_hidden},
                               {"learning_rate", cfg_.predictor_learning_rate},
                               {"buffer", cfg_.predictor_buffer}, {"batch", cfg_.predictor_batch},
                               {"every", cfg_.predictor_every}, {"reward", cfg_.predictor_reward},
                               {"reward_blend", cfg_.predictor_reward_blend},
                               {"embedding", cfg_.predictor_embedding}}},
                             {"net_update_rate", cfg_.net_update_rate},
                             {"actor_ema", cfg_.actor_ema},
                             {"learning_rates",
                              {{"actor", cfg_.actor_learning_rate}, {"critic", cfg_.critic_learning_rate},
                               {"alpha", cfg_.alpha_learning_rate}, {"decay_from", cfg_.lr_decay_from},
                               {"decay_steps", cfg_.lr_decay_steps}, {"final_scale", cfg_.lr_final_scale}}}};
  if (cfg_.algo != "coadm") {
    run_json["baseline_settings"] = {{"epsilon_start", cfg_.epsilon_start}, {"epsilon_final", cfg_.epsilon_final},
                                     {"epsilon_decay_steps", cfg_.epsilon_decay_steps},
                                     {"policy_noise", cfg_.policy_noise}, {"noise_clip", cfg_.noise_clip},
                                     {"policy_delay", cfg_.policy_delay}, {"action_l2", cfg_.action_l2},
                                     {"prioritized_replay", cfg_.prioritized_replay}};
  }
  write_text_atomic(dir_ / "run.json", run_json.dump(2) + "\n");

  publish();
  CollectorConfig cc = for_worlds(collection_config(cfg_), cfg_.num_envs, c_.env_steps);
  cc.threads = cfg_.threads;
  // A resumed run continues on fresh scenario seeds.
  cc.seed = cfg_.seed * 1000003ull + static_cast<uint64_t>(c_.env_steps);
  if (layout_.expert) {
    if (!run_.make_expert) {
      throw UserError(cfg_.source + ": expert '" + cfg_.expert + "' is configured but this trainer "
                      "was given no planner to build it from");
    }
    cc.make_expert = run_.make_expert;
  }
  // The collector thread's failure, handed to this thread under a lock.
  struct Failure {
    std::mutex mu;
    std::exception_ptr error;
    std::atomic<bool> set{false};
    void put(std::exception_ptr e) {
      std::lock_guard<std::mutex> lock(mu);
      error = std::move(e);
      set.store(true, std::memory_order_release);
    }
    void rethrow() {
      if (!set.load(std::memory_order_acquire)) return;
      std::lock_guard<std::mutex> lock(mu);
      std::rethrow_exception(error);
    }
  } collector_failure;
  std::atomic<bool> stop{false};
  std::thread collector;
  if (!remote_) {
    collector = std::thread([&] {
      try {
        Collector col(run_.world, cc, transport_, transport_);
        col.run(stop);
      } catch (...) {
        collector_failure.put(std::current_exception());
        transport_.close();
      }
    });
  }
  auto stop_collector = [&] {
    stop = true;
    transport_.close();
    if (collector.joinable()) collector.join();
  };

  const int64_t start_steps = c_.env_steps;
  const uint64_t start_updates = learner_->updates();
  const int64_t budget = cfg_.stepsize;
  // The progress line counts whichever budget ends the run first: world
  // decisions, or wall seconds when --minutes binds.
  const bool by_time = cfg_.max_minutes > 0;
  const double wall0 = c_.wall_s;
  Progress progress(by_time ? "train (wall)" : "train",
                    static_cast<uint64_t>(by_time ? std::max(1.0, cfg_.max_minutes * 60.0 - wall0)
                                                  : static_cast<double>(std::max<int64_t>(1, budget - start_steps))),
                    by_time ? "s" : "steps", run_.progress ? stderr : nullptr);
  auto last_log = Clock::now(), last_ckpt = Clock::now(), last_progress = Clock::now();
  int64_t log_steps = c_.env_steps;
  uint64_t log_updates = learner_->updates();
  std::string stop_reason;
  try {
    while (true) {
      // Take what has arrived; wait briefly when there is nothing to learn from.
      const bool warm = c_.collected >= cfg_.learning_starts && replay_.size() > 0;
      const bool due = warm && static_cast<double>(c_.sampled) <
                                   cfg_.replay_ratio * static_cast<double>(c_.collected);
      // Backpressure: while updates are due nothing is taken, so the queue
      // fills and the collector waits; the replay ratio holds either way.
      if (!due) {
        if (auto chunk = source_.pop(std::chrono::milliseconds(20))) ingest(std::move(*chunk));
      }
      collector_failure.rethrow();
      if (due) learn_once();

      const double w = wall();
      if (c_.env_steps >= budget) stop_reason = "step budget";
      else if (c_.episodes >= cfg_.episodes) stop_reason = "episode budget";
      else if (cfg_.max_minutes > 0 && w >= cfg_.max_minutes * 60.0) stop_reason = "time budget";
      else if (interrupt_ && interrupt_->load()) stop_reason = "interrupted";
      const auto now = Clock::now();
      const double since_log = std::chrono::duration<double>(now - last_log).count();
      if (since_log >= cfg_.log_every_s || !stop_reason.empty()) {
        const double sr = static_cast<double>(c_.env_steps - log_steps) / std::max(1e-9, since_log);
        const double ur = static_cast<double>(learner_->updates() - log_updates) / std::max(1e-9, since_log);
        write_log_row(w, sr, ur);
        write_edges_rows(w);
        last_log = now;
        log_steps = c_.env_steps;
        log_updates = learner_->updates();
      }
      if (cfg_.eval_every > 0 && c_.env_steps >= c_.next_eval) {
        run_eval(w);
        c_.next_eval += cfg_.eval_every;
      }
      const double since_ckpt = std::chrono::duration<double>(now - last_ckpt).count();
      if (since_ckpt >= cfg_.checkpoint_every_s || (since_ckpt >= 1.0 && source_.wants_commit())) {
        write_checkpoint();
        last_ckpt = now;
      }
      if (run_.progress && (now - last_progress > std::chrono::milliseconds(250) || !stop_reason.empty())) {
        last_progress = now;
        const RecentEpisodes recent = recent_means();
        const double session_s = std::chrono::duration<double>(now - start_).count();
        progress.update(by_time ? static_cast<uint64_t>(w - wall0)
                                : static_cast<uint64_t>(std::max<int64_t>(0, c_.env_steps - start_steps)),
                        fmt::format("{}upd {} ({:.1f}/s)  ep {}  succ {}  ret {}  "
                                    "Lq {:.3g}{}{}{}{}{}",
                                    by_time ? fmt::format("steps {} ({:.0f}/s)  ", c_.env_steps,
                                                          static_cast<double>(c_.env_steps - start_steps) /
                                                              std::max(1e-3, session_s))
                                            : "",
                                    learner_->updates(),
                                    static_cast<double>(learner_->updates() - start_updates) / std::max(1e-3, session_s),
                                    c_.episodes,
                                    std::isfinite(recent.success) ? fmt::format("{:.0f}%", 100.0 * recent.success) : "-",
                                    std::isfinite(recent.return_mean) ? fmt::format("{:.1f}", recent.return_mean) : "-",
                                    last_.critic_loss,
                                    // What the algorithm has: an actor loss, temperatures, epsilon.
                                    is_value_based(cfg_.algo)
                                        ? fmt::format("  eps {:.2f}", epsilon_now())
                                        : fmt::format("  Lpi {:.3g}", last_.actor_loss),
                                    cfg_.algo == "coadm" ? fmt::format("  alpha {:.3f}", last_.alpha_mean) : "",
                                    layout_.expert ? fmt::format("  bc {:.3g}{}", last_.bc_loss,
                                                                 last_options_.bc_only ? " (warm start)" : "")
                                                   : "",
                                    predictor_ && std::isfinite(last_predictor_.loss)
                                        ? fmt::format("  pred {:.3g} (cv {:.3g})", last_predictor_.loss,
                                                      last_predictor_.constant_velocity_loss)
                                        : "",
                                    blowups_ + dropped_items_ > 0
                                        ? fmt::format("  blow-ups {}  dropped {}", blowups_, dropped_items_)
                                        : "",
                                    remote_ ? edges_summary() : ""));
      }
      if (!stop_reason.empty()) break;
    }
  } catch (...) {
    stop_collector();
    throw;
  }
  stop_collector();
  collector_failure.rethrow();

  const double w = wall();
  run_eval(w);
  write_checkpoint();
  const ActorModel actor = current_actor();
  actor.save(dir_ / "actor.pt");
  if (!ema_.empty()) {
    ema_actor().save(dir_ / "actor_ema.pt");
    summary_.ema_actor_path = (dir_ / "actor_ema.pt").string();
  }
  if (remote_) publish(/*final=*/true);  // the edges stop
  progress.finish(fmt::format("{}: {} steps, {} episodes, {} updates ({} skipped), {} numerical "
                              "blow-ups, {} non-finite items dropped", stop_reason, c_.env_steps,
                              c_.episodes, learner_->updates(), learner_->skipped(), blowups_, dropped_items_));
  if (run_.plots) {
    run_plot_script("plot_train.py", {dir_.string()});
  }
  summary_.env_steps = c_.env_steps;
  summary_.episodes = c_.episodes;
  summary_.updates = static_cast<int64_t>(learner_->updates());
  summary_.skipped = static_cast<int64_t>(learner_->skipped());
  summary_.wall_s = w;
  summary_.actor_path = (dir_ / "actor.pt").string();
  summary_.checkpoint_path = ckpt.string();
  summary_.interrupted = stop_reason == "interrupted";
  return summary_;
}

}  // namespace

TrainSummary train(const TrainRun& run, const std::atomic<bool>* interrupt) {
  validate(run.cfg, run.world);
  // Keep libtorch's large temporaries on the heap instead of fresh mmaps:
  // about a third fewer page faults per update (DESIGN.md, measured facts).
  mallopt(M_MMAP_THRESHOLD, 32 << 20);
  mallopt(M_TRIM_THRESHOLD, 256 << 20);
  Job job(run, interrupt);
  return job.run();
}

}  // namespace coadm::edgecloud
