#include "sim/world.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "core/error.hpp"
#include "sim/actions.hpp"
#include "sim/reward.hpp"

namespace coadm::sim {

using Eigen::Vector3d;

const char* to_string(UavStatus s) {
  switch (s) {
    case UavStatus::kFlying: return "flying";
    case UavStatus::kDone: return "done";
    case UavStatus::kCrashed: return "crashed";
  }
  return "?";
}

const char* to_string(CrashCause c) {
  switch (c) {
    case CrashCause::kNone: return "none";
    case CrashCause::kObstacle: return "obstacle";
    case CrashCause::kUav: return "uav";
    case CrashCause::kGround: return "ground";
    case CrashCause::kAltitude: return "altitude";
    case CrashCause::kNumerical: return "numerical";
  }
  return "?";
}

const char* to_string(EpisodeEnd e) {
  switch (e) {
    case EpisodeEnd::kRunning: return "running";
    case EpisodeEnd::kSuccess: return "success";
    case EpisodeEnd::kCrash: return "crash";
    case EpisodeEnd::kTimeout: return "timeout";
    case EpisodeEnd::kStopped: return "stopped";
  }
  return "?";
}

const char* reward_term_name(int t) {
  static const char* names[kNumRewardTerms] = {"speed", "angular", "obstacle", "formation",
                                               "progress", "goal", "crash", "time"};
  return t >= 0 && t < kNumRewardTerms ? names[t] : "?";
}

namespace {
Vector3d yaw_rotate(const Vector3d& v, double yaw) {
  const double c = std::cos(yaw), s = std::sin(yaw);
  return {c * v.x() - s * v.y(), s * v.x() + c * v.y(), v.z()};
}
float clip(double x, double lo, double hi) { return static_cast<float>(std::clamp(x, lo, hi)); }
}  // namespace

World::World(const WorldConfig& config, uint64_t seed) : cfg_(config), rng_(seed), noise_rng_(seed) {
  validate(cfg_, cfg_.source);
  n_ = cfg_.episode.n_uav;
  substeps_ = sim::substeps(cfg_.episode);
  const bool mr = cfg_.airframe.type == AirframeType::kMultirotor;
  done_mode_ = cfg_.episode.done_mode;
  if (done_mode_ == DoneMode::kAuto) done_mode_ = mr ? DoneMode::kHold : DoneMode::kRemove;
  if (mr && done_mode_ == DoneMode::kLoiter) done_mode_ = DoneMode::kHold;
  if (!mr && done_mode_ == DoneMode::kHold) done_mode_ = DoneMode::kLoiter;  // cannot hover
  layout_ = ObsLayout::make(cfg_.sensor, n_);
  if (mr) mr_model_ = std::make_unique<MultirotorModel>(cfg_.airframe.multirotor, cfg_.airframe.physics);
  slots_formation_ = formation_slots(cfg_.formation, n_);

  // Preallocate everything step() touches.
  const auto un = static_cast<size_t>(n_);
  WorldState& s = state_;
  s.mr.resize(un);
  s.mrc.resize(un);
  s.mr_cmd.resize(un);
  s.fw.resize(un);
  s.fw_cmd.resize(un);
  s.pos.resize(un);
  s.vel.resize(un);
  s.rpy.resize(un);
  s.omega.resize(un);
  s.status.resize(un);
  s.cause.resize(un);
  s.done_time_s.resize(un);
  s.path_length_m.resize(un);
  s.goal_dist_m.resize(un);
  s.action.resize(un * kActionDim);
  s.reward.resize(un);
  s.reward_terms.resize(un * kNumRewardTerms);
  s.just_finished.resize(un);
  s.clearance_m.assign(un, std::numeric_limits<double>::infinity());
  s.events.reserve(2 * un);
  s.received.resize(un * un);
  s.history.assign(static_cast<size_t>(cfg_.comm.latency_decisions + 1),
                   std::vector<WorldState::Packet>(un));
  s.comm_adjacency.resize(un * un);
  obs_own_.resize(un * static_cast<size_t>(layout_.size));
  gstate_own_.resize(static_cast<size_t>(layout_.global_size));
  obs_ = obs_own_;
  gstate_ = gstate_own_;
  views_.resize(un);
  nbrs_.assign(un, std::vector<NeighbourInfo>(static_cast<size_t>(std::max(1, layout_.neighbours))));
  ranges_.assign(un, std::vector<float>(static_cast<size_t>(layout_.rays)));
  ray_world_.assign(un, std::vector<Vector3d>(static_cast<size_t>(layout_.rays)));
  sensed_.assign(un, {});
  for (auto& v : sensed_) v.reserve(256);
  nearest_.resize(un);
  scratch_ids_.reserve(256);
  scratch_nbr_.reserve(un);
  reset();
}

World::~World() = default;

void World::bind(std::span<float> obs, std::span<float> global_state) {
  if (obs.empty()) {
    obs_ = obs_own_;
    gstate_ = gstate_own_;
    return;
  }
  COADM_CHECK(obs.size() == obs_own_.size() && global_state.size() == gstate_own_.size(),
              "bound buffers have the wrong size");
  std::copy(obs_.begin(), obs_.end(), obs.begin());
  std::copy(gstate_.begin(), gstate_.end(), global_state.begin());
  obs_ = obs;
  gstate_ = global_state;
}

PolicySpec World::policy_spec() const {
  PolicySpec p;
  p.obs_dim = layout_.size;
  p.n_uav = n_;
  p.airframe = cfg_.airframe.type;
  p.decision_dt_s = cfg_.episode.decision_dt_s;
  return p;
}

void World::reset() { start_episode(rng_.next_u64()); }
void World::reset(uint64_t scenario_seed) { start_episode(scenario_seed); }

void World::start_episode(uint64_t seed) {
  scenario_ = std::make_unique<Scenario>(generate_scenario(cfg_, seed));
  offsets_ = rotate_slots(slots_formation_, scenario_->heading);
  noise_rng_.reseed(seed ^ 0x5eed5eed5eedULL);
  WorldState& s = state_;
  s.time_s = 0;
  s.step = 0;
  s.decision = 0;
  s.waypoint = 0;
  s.end = EpisodeEnd::kRunning;
  s.events.clear();
  s.bad_actions = 0;
  const NoiseConfig& nc = cfg_.sensor.noise;
  s.noise_scale = nc.enabled ? (nc.randomize_per_episode ? noise_rng_.uniform() : 1.0) : 0.0;
  const double heading = scenario_->heading;
  Rng jitter_rng(seed ^ 0x717e7ULL);
  for (int i = 0; i < n_; ++i) {
    Vector3d p0 = scenario_->start + offsets_[static_cast<size_t>(i)];
    if (cfg_.episode.start_jitter_m > 0) {  // uniform in a horizontal disc
      const double r = cfg_.episode.start_jitter_m * std::sqrt(jitter_rng.uniform());
      const double a = jitter_rng.uniform(-M_PI, M_PI);
      p0 += Vector3d(r * std::cos(a), r * std::sin(a), 0.0);
    }
    if (mr_model_) {
      s.mr[i] = multirotor_hover_state(*mr_model_, p0, heading);
      s.mrc[i] = MultirotorControllerState{heading, Vector3d::Zero()};
      s.mr_cmd[i] = MultirotorCommand{};
    } else {
      const FixedWingParams& fp = cfg_.airframe.fixedwing;
      s.fw[i] = FixedWingState{p0, 0.5 * (fp.min_speed_mps + fp.max_speed_mps), heading, 0.0, 0.0};
      s.fw_cmd[i] = FixedWingCommand{s.fw[i].airspeed, 0.0, 0.0};
    }
    s.omega[i].setZero();  // fixed-wing rates come from finite differences
    s.status[i] = UavStatus::kFlying;
    s.cause[i] = CrashCause::kNone;
    s.done_time_s[i] = 0;
    s.path_length_m[i] = 0;
    s.just_finished[i] = 0;
    sync_kinematics(i);
    s.goal_dist_m[i] = (final_goal(i) - s.pos[i]).norm();
  }
  std::fill(s.action.begin(), s.action.end(), 0.0f);
  std::fill(s.reward.begin(), s.reward.end(), 0.0f);
  std::fill(s.reward_terms.begin(), s.reward_terms.end(), 0.0f);
  std::fill(s.clearance_m.begin(), s.clearance_m.end(), std::numeric_limits<double>::infinity());
  for (auto& p : s.received) p = WorldState::Packet{Vector3d::Zero(), Vector3d::Zero(), -1e9};
  for (auto& h : s.history) {
    for (auto& p : h) p = WorldState::Packet{Vector3d::Zero(), Vector3d::Zero(), -1e9};
  }
  s.history_head = 0;
  update_comm();
  for (int i = 0; i < n_; ++i) sense(i);
  write_global_state();
  if (observer_) observer_->on_reset(*this);
}

Vector3d World::final_goal(int i) const {
  return scenario_->goal + offsets_[static_cast<size_t>(i)];
}

Vector3d World::swarm_centre() const {
  // Virtual-leader estimate: mean of p_j - d_j over UAVs still in the air
  // (removed ones count at their goal slot; crashed ones not at all).
  Vector3d c = Vector3d::Zero();
  int k = 0;
  for (int j = 0; j < n_; ++j) {
    if (state_.status[j] == UavStatus::kCrashed) continue;
    const bool removed = state_.status[j] == UavStatus::kDone && done_mode_ == DoneMode::kRemove;
    c += (removed ? final_goal(j) : state_.pos[j]) - offsets_[static_cast<size_t>(j)];
    ++k;
  }
  return k > 0 ? Vector3d(c / k) : scenario_->goal;
}

Vector3d World::slot(int i) const { return swarm_centre() + offsets_[static_cast<size_t>(i)]; }

bool World::uav_present(int i) const {
  const UavStatus st = state_.status[i];
  return st == UavStatus::kFlying || (st == UavStatus::kDone && done_mode_ == DoneMode::kHold);
}

void World::sync_kinematics(int i, bool with_attitude) {
  WorldState& s = state_;
  if (mr_model_) {
    const MultirotorState& m = s.mr[i];
    s.pos[i] = m.pos;
    s.vel[i] = m.vel;
    s.omega[i] = m.omega;
    if (with_attitude) s.rpy[i] = quat_to_rpy(m.att);
  } else {
    const FixedWingState& f = s.fw[i];
    s.pos[i] = f.pos;
    s.vel[i] = fixedwing_velocity(f);
    s.rpy[i] = Vector3d(f.bank, f.gamma, f.heading);
  }
}

void World::step(std::span<const float> actions) {
  COADM_CHECK(!episode_over(), "World::step called after the episode ended; call reset()");
  COADM_CHECK(actions.size() == static_cast<size_t>(n_ * kActionDim), "actions must be n_uav x 4");
  WorldState& s = state_;
  std::fill(s.just_finished.begin(), s.just_finished.end(), 0);
  for (int i = 0; i < n_; ++i) {
    std::span<float> a(&s.action[static_cast<size_t>(i * kActionDim)], kActionDim);
    std::copy_n(&actions[static_cast<size_t>(i * kActionDim)], kActionDim, a.begin());
    if (s.status[i] == UavStatus::kCrashed) continue;
    if (s.status[i] == UavStatus::kDone) {
      if (done_mode_ == DoneMode::kRemove) continue;
      // Parked: hold the goal slot (multi-rotor) or loiter about it (fixed-wing).
      const Vector3d to_goal = final_goal(i) - s.pos[i];
      Vector3d v = to_goal;
      if (!mr_model_) {
        const Vector3d radial(-to_goal.x(), -to_goal.y(), 0.0);
        const double r = std::max(radial.norm(), 1e-6);
        const double r_loiter = 1.5 * cfg_.airframe.fixedwing.max_speed_mps /
                                cfg_.airframe.fixedwing.max_turn_rate_rps;
        const Vector3d tangent(-radial.y() / r, radial.x() / r, 0.0);
        v = cfg_.airframe.fixedwing.min_speed_mps * tangent + 0.5 * (r_loiter - r) * radial / r;
        v.z() = 0.5 * to_goal.z();
      }
      LocalView tv = views_[static_cast<size_t>(i)];
      tv.pos = s.pos[i];
      tv.vel = s.vel[i];
      tv.rpy = s.rpy[i];
      tv.airspeed = mr_model_ ? s.vel[i].norm() : s.fw[i].airspeed;
      action_from_velocity(tv, v, 0.0, a);
    }
    s.bad_actions += sanitize_action(a);
    if (mr_model_) {
      s.mr_cmd[i] = multirotor_command(cfg_.airframe.multirotor, s.rpy[i].z(), a);
    } else {
      s.fw_cmd[i] = fixedwing_command(cfg_.airframe.fixedwing, s.fw[i], a);
    }
  }
  for (int k = 0; k < substeps_ && !episode_over(); ++k) physics_step();
  finish_decision();
}

void World::simulate(int physics_steps) {
  for (int k = 0; k < physics_steps && !episode_over(); ++k) physics_step();
  for (int i = 0; i < n_; ++i) sync_kinematics(i, true);
}

void World::physics_step() {
  WorldState& s = state_;
  const double dt = cfg_.episode.sim_dt_s;
  for (int i = 0; i < n_; ++i) {
    if (s.status[i] == UavStatus::kCrashed) continue;
    if (s.status[i] == UavStatus::kDone && done_mode_ == DoneMode::kRemove) continue;
    const Vector3d before = s.pos[i];
    if (mr_model_) {
      const Eigen::Vector4d w = multirotor_control(*mr_model_, s.mr[i], s.mr_cmd[i], s.mrc[i], dt);
      multirotor_step(*mr_model_, s.mr[i], w, dt);
    } else {
      const FixedWingState prev = s.fw[i];
      fixedwing_step(cfg_.airframe.fixedwing, cfg_.airframe.physics, s.fw[i], s.fw_cmd[i], dt);
      s.omega[i] = Vector3d(s.fw[i].bank - prev.bank, s.fw[i].gamma - prev.gamma,
                            std::remainder(s.fw[i].heading - prev.heading, 2 * M_PI)) / dt;
    }
    // Euler angles only at decisions (observation); physics needs none.
    sync_kinematics(i, false);
    if (s.status[i] == UavStatus::kFlying) s.path_length_m[i] += (s.pos[i] - before).norm();
  }
  s.time_s += dt;
  ++s.step;
  for (int i = 0; i < n_; ++i) {
    if (s.status[i] == UavStatus::kFlying) check_events(i);
  }
  // UAV-UAV separation below the sum of body radii.
  const double sep = 2.0 * cfg_.airframe.body_radius();
  for (int i = 0; i < n_; ++i) {
    if (!uav_present(i)) continue;
    for (int j = i + 1; j < n_; ++j) {
      if (!uav_present(j)) continue;
      if ((s.pos[i] - s.pos[j]).squaredNorm() < sep * sep) {
        for (int u : {i, j}) {
          if (s.status[u] == UavStatus::kCrashed) continue;
          s.status[u] = UavStatus::kCrashed;
          s.cause[u] = CrashCause::kUav;
          s.done_time_s[u] = s.time_s;
          s.just_finished[u] = 1;
          s.events.push_back({s.time_s, u, UavStatus::kCrashed, CrashCause::kUav});
        }
      }
    }
  }
  // Episode end.
  bool any_flying = false, any_crash = false, all_done = true;
  for (int i = 0; i < n_; ++i) {
    any_flying |= s.status[i] == UavStatus::kFlying;
    any_crash |= s.status[i] == UavStatus::kCrashed;
    all_done &= s.status[i] == UavStatus::kDone;
  }
  if (all_done) {
    s.end = EpisodeEnd::kSuccess;
  } else if (any_crash && cfg_.episode.end_on_crash) {
    s.end = EpisodeEnd::kCrash;
  } else if (!any_flying) {
    s.end = EpisodeEnd::kStopped;
  } else if (s.time_s >= cfg_.episode.time_limit_s - 1e-9) {
    s.end = EpisodeEnd::kTimeout;
  }
}

void World::check_events(int i) {
  WorldState& s = state_;
  const Vector3d& p = s.pos[i];
  CrashCause cause = CrashCause::kNone;
  const double half_height = 0.5 * (mr_model_ ? cfg_.airframe.multirotor.size_m.z()
                                              : cfg_.airframe.fixedwing.size_m.z());
  const bool att_ok = mr_model_ ? s.mr[i].att.coeffs().allFinite() : std::isfinite(s.fw[i].bank);
  if (!p.allFinite() || !s.vel[i].allFinite() || !att_ok || p.norm() > 1e7) {
    cause = CrashCause::kNumerical;
    ++numerical_failures_;
  } else if (p.z() < half_height) {
    cause = CrashCause::kGround;
  } else if (p.z() > cfg_.airframe.max_altitude()) {
    cause = CrashCause::kAltitude;
  } else if (scenario_->field.in_contact(p, cfg_.airframe.body_radius())) {
    cause = CrashCause::kObstacle;
  }
  if (cause != CrashCause::kNone) {
    s.status[i] = UavStatus::kCrashed;
    s.cause[i] = cause;
    s.done_time_s[i] = s.time_s;
    s.just_finished[i] = 1;
    s.events.push_back({s.time_s, i, UavStatus::kCrashed, cause});
    return;
  }
  const bool final_target = s.waypoint + 1 == static_cast<int>(scenario_->waypoints.size());
  if (final_target && (p - final_goal(i)).norm() < cfg_.episode.goal_radius_m) {
    s.status[i] = UavStatus::kDone;
    s.done_time_s[i] = s.time_s;
    s.just_finished[i] = 1;
    s.events.push_back({s.time_s, i, UavStatus::kDone, CrashCause::kNone});
  }
}

void World::finish_decision() {
  WorldState& s = state_;
  ++s.decision;
  for (int i = 0; i < n_; ++i) sync_kinematics(i, true);
  // The swarm moves on to its next target when its centre is close enough.
  const int last = static_cast<int>(scenario_->waypoints.size()) - 1;
  if (s.waypoint < last &&
      (swarm_centre() - scenario_->waypoints[static_cast<size_t>(s.waypoint)]).norm() <
          cfg_.episode.waypoint_radius_m) {
    ++s.waypoint;
  }
  update_comm();
  for (int i = 0; i < n_; ++i) sense(i);
  compute_rewards();
  write_global_state();
  if (observer_) observer_->on_decision(*this);
}

void World::update_comm() {
  WorldState& s = state_;
  const size_t un = static_cast<size_t>(n_);
  const double nsig = s.noise_scale;
  const NoiseConfig& nc = cfg_.sensor.noise;
  // Each UAV broadcasts its sensed position and velocity.
  const int depth = static_cast<int>(s.history.size());
  s.history_head = (s.history_head + 1) % depth;
  auto& snap = s.history[static_cast<size_t>(s.history_head)];
  for (int j = 0; j < n_; ++j) {
    snap[j].pos = s.pos[j];
    snap[j].vel = s.vel[j];
    if (nsig > 0) {
      for (int a = 0; a < 3; ++a) {
        snap[j].pos(a) += noise_rng_.normal(0.0, nc.pos_sigma_m * nsig);
        snap[j].vel(a) += noise_rng_.normal(0.0, nc.vel_sigma_mps * nsig);
      }
    }
    snap[j].time_s = s.time_s;
  }
  // Oldest snapshot in the ring is `latency` decisions old.
  const auto& delayed = s.history[static_cast<size_t>((s.history_head + 1) % depth)];
  const double eps2 = cfg_.comm.range_m * cfg_.comm.range_m;
  auto removed = [&](int u) {
    return s.status[u] == UavStatus::kDone && done_mode_ == DoneMode::kRemove;
  };
  for (int i = 0; i < n_; ++i) {
    for (int j = 0; j < n_; ++j) {
      uint8_t& adj = s.comm_adjacency[static_cast<size_t>(i) * un + static_cast<size_t>(j)];
      adj = 0;
      if (i == j || s.status[i] == UavStatus::kCrashed || s.status[j] == UavStatus::kCrashed) continue;
      if (removed(i) || removed(j) || (s.pos[i] - s.pos[j]).squaredNorm() >= eps2) continue;
      adj = 1;
      if (cfg_.comm.packet_loss > 0 && noise_rng_.uniform() < cfg_.comm.packet_loss) continue;
      if (delayed[j].time_s > -1e8) s.received[static_cast<size_t>(i) * un + static_cast<size_t>(j)] = delayed[j];
    }
  }
}

void World::sense(int i) {
  const WorldState& s = state_;
  const auto ui = static_cast<size_t>(i);
  const SensorConfig& sc = cfg_.sensor;
  const NoiseConfig& nc = sc.noise;
  const double nsig = s.noise_scale;
  const geom::ObstacleField& field = scenario_->field;
  LocalView& v = views_[ui];

  // Own state as sensed.
  v.uav = i;
  v.time_s = s.time_s;
  v.airframe = &cfg_.airframe;
  v.pos = s.pos[i];
  v.vel = s.vel[i];
  v.rpy = s.rpy[i];
  v.omega = s.omega[i];
  v.airspeed = mr_model_ ? s.vel[i].norm() : s.fw[i].airspeed;
  if (nsig > 0) {
    for (int a = 0; a < 3; ++a) {
      v.pos(a) += noise_rng_.normal(0.0, nc.pos_sigma_m * nsig);
      v.vel(a) += noise_rng_.normal(0.0, nc.vel_sigma_mps * nsig);
      v.rpy(a) += noise_rng_.normal(0.0, nc.att_sigma_rad * nsig);
      v.omega(a) += noise_rng_.normal(0.0, nc.rate_sigma_rps * nsig);
    }
  }
  const Vector3d target = scenario_->waypoints[static_cast<size_t>(s.waypoint)];
  v.offset = offsets_[ui];
  v.formation_offsets = offsets_;
  v.goal = target + offsets_[ui];
  v.slot = slot(i);
  v.formation_heading = scenario_->heading;
  v.final_target = s.waypoint + 1 == static_cast<int>(scenario_->waypoints.size());
  v.field = &field;
  v.sensing_range = sc.range_m;

  // Obstacles within sensing range (true geometry) and the nearest one.
  std::vector<int>& ids = sensed_[ui];
  field.gather(s.pos[i], sc.range_m, ids);
  nearest_[ui] = field.nearest(s.pos[i], ids);
  if (nearest_[ui].distance > sc.range_m) nearest_[ui] = geom::Nearest{};
  v.sensed_obstacles = ids;

  // Range finder in the heading frame; the ground plane z = 0 is sensed too.
  const double yaw = s.rpy[i].z();
  std::vector<float>& rng_out = ranges_[ui];
  std::vector<Vector3d>& dirs = ray_world_[ui];
  for (int r = 0; r < layout_.rays; ++r) {
    const Vector3d d = yaw_rotate(layout_.ray_dirs[static_cast<size_t>(r)], yaw);
    dirs[static_cast<size_t>(r)] = d;
    double t = sc.range_m;
    if (!ids.empty()) t = std::min(t, field.raycast(s.pos[i], d, sc.range_m, ids).t);
    if (d.z() < -1e-9) t = std::min(t, std::max(0.0, s.pos[i].z()) / -d.z());
    if (nsig > 0 && t < sc.range_m) t += noise_rng_.normal(0.0, nc.range_sigma_m * nsig);
    rng_out[static_cast<size_t>(r)] = static_cast<float>(std::clamp(t, 0.0, sc.range_m));
  }
  v.ranges = rng_out;
  v.ray_dirs = dirs;

  // Neighbours from received data: within comm range and fresh, nearest first.
  auto& cand = scratch_nbr_;
  cand.clear();
  const size_t un = static_cast<size_t>(n_);
  for (int j = 0; j < n_; ++j) {
    if (j == i) continue;
    const WorldState::Packet& p = s.received[ui * un + static_cast<size_t>(j)];
    if (p.time_s < -1e8 || s.time_s - p.time_s > cfg_.comm.max_age_s + 1e-9) continue;
    if (s.status[j] == UavStatus::kCrashed) continue;
    const double d = (p.pos - v.pos).norm();
    if (d < cfg_.comm.range_m) cand.emplace_back(d, j);
  }
  std::sort(cand.begin(), cand.end());
  const size_t k = std::min(cand.size(), static_cast<size_t>(layout_.neighbours));
  std::vector<NeighbourInfo>& nb = nbrs_[ui];
  for (size_t q = 0; q < k; ++q) {
    const int j = cand[q].second;
    const WorldState::Packet& p = s.received[ui * un + static_cast<size_t>(j)];
    nb[q] = NeighbourInfo{j, p.pos - v.pos, p.vel - v.vel, s.time_s - p.time_s};
  }
  v.neighbours = std::span<const NeighbourInfo>(nb.data(), k);

  // Flat features in the heading frame (layout in sim/observation.hpp).
  float* o = obs_.data() + ui * static_cast<size_t>(layout_.size);
  const double vmax = cfg_.airframe.max_speed();
  const double len = std::max(1.0, cfg_.scenario.length_m);
  const Vector3d to_goal = yaw_rotate(v.goal - v.pos, -v.rpy.z());
  const double gd = to_goal.norm();
  const Vector3d gdir = gd > 1e-9 ? Vector3d(to_goal / gd) : Vector3d::Zero();
  const Vector3d to_slot = yaw_rotate(v.slot - v.pos, -v.rpy.z()) / cfg_.formation.spacing_m;
  const Vector3d vel_h = yaw_rotate(v.vel, -v.rpy.z()) / vmax;
  const double wmax = cfg_.airframe.max_angular_rate();
  for (int a = 0; a < 3; ++a) {
    o[a] = static_cast<float>(gdir(a));
    o[4 + a] = clip(to_slot(a), -5, 5);
    o[7 + a] = clip(vel_h(a), -3, 3);
    o[14 + a] = clip(v.omega(a) / wmax, -5, 5);
  }
  o[3] = clip(gd / len, 0, 2);
  o[10] = static_cast<float>(v.rpy.x());
  o[11] = static_cast<float>(v.rpy.y());
  const double dyaw = v.rpy.z() - scenario_->heading;
  o[12] = static_cast<float>(std::sin(dyaw));
  o[13] = static_cast<float>(std::cos(dyaw));
  o[17] = clip((v.pos.z() - v.goal.z()) / cfg_.scenario.altitude_m, -2, 2);
  o[18] = static_cast<float>(s.time_s / cfg_.episode.time_limit_s);
  float* nbo = o + layout_.neighbour_offset;
  for (int q = 0; q < layout_.neighbours; ++q) {
    float* e = nbo + q * ObsLayout::kNeighbourStride;
    if (static_cast<size_t>(q) < k) {
      const Vector3d rp = yaw_rotate(nb[static_cast<size_t>(q)].rel_pos, -v.rpy.z()) / cfg_.comm.range_m;
      const Vector3d rv = yaw_rotate(nb[static_cast<size_t>(q)].rel_vel, -v.rpy.z()) / vmax;
      e[0] = 1.0f;
      for (int a = 0; a < 3; ++a) {
        e[1 + a] = static_cast<float>(rp(a));
        e[4 + a] = clip(rv(a), -3, 3);
      }
    } else {
      std::fill(e, e + ObsLayout::kNeighbourStride, 0.0f);
    }
  }
  float* ro = o + layout_.ray_offset;
  for (int r = 0; r < layout_.rays; ++r) ro[r] = static_cast<float>(rng_out[static_cast<size_t>(r)] / sc.range_m);
}

void World::compute_rewards() {
  WorldState& s = state_;
  const RewardConfig& rc = cfg_.reward;
  const double vmax = cfg_.airframe.max_speed();
  const double v_opt = rc.optimal_speed_frac * vmax;
  const double body = cfg_.airframe.body_radius();
  const double dt = cfg_.episode.decision_dt_s;
  const double len = std::max(1.0, cfg_.scenario.length_m);
  for (int i = 0; i < n_; ++i) {
    const auto ui = static_cast<size_t>(i);
    float* t = &s.reward_terms[ui * kNumRewardTerms];
    std::fill(t, t + kNumRewardTerms, 0.0f);
    const double dist = (final_goal(i) - s.pos[i]).norm();
    if (s.status[i] == UavStatus::kFlying || s.just_finished[i]) {
      const Vector3d goal = views_[ui].goal;
      const Vector3d to_goal = goal - s.pos[i];
      // Desired speed: v_opt, slowing within 2 s of the goal slot.
      const double v_des = std::min(v_opt, 0.5 * to_goal.norm());
      const double speed = s.vel[i].norm();
      // Potential field force and clearance to obstacles and neighbours.
      Vector3d force = attraction_force(s.pos[i], goal, rc.attraction_gain);
      const double goal_factor = std::pow(to_goal.norm() / len, rc.goal_exponent);
      double clearance = std::numeric_limits<double>::infinity();
      const geom::Nearest& nr = nearest_[ui];
      if (nr.obstacle >= 0) {
        const double c = nr.distance - body;
        Vector3d away = s.pos[i] - nr.closest;
        away = away.norm() > 1e-9 ? Vector3d(away.normalized()) : Vector3d::UnitZ();
        force += repulsion_force(c, away, rc.repulsion_gain, rc.influence_distance_m, goal_factor);
        clearance = std::min(clearance, c);
      }
      for (int j = 0; j < n_; ++j) {
        if (j == i || !uav_present(j)) continue;
        const Vector3d d = s.pos[i] - s.pos[j];
        const double c = d.norm() - 2 * body;
        if (c < rc.influence_distance_m) {
          force += repulsion_force(c, d.normalized(), rc.repulsion_gain, rc.influence_distance_m,
                                   goal_factor);
        }
        clearance = std::min(clearance, c);
      }
      s.clearance_m[ui] = clearance;
      const double rate_dps = s.omega[i].norm() * 180.0 / M_PI;
      t[kRSpeed] = static_cast<float>(rc.w_speed * speed_reward(speed, v_des, v_opt));
      t[kRAngular] = static_cast<float>(rc.w_angular * angular_reward(rate_dps, 0.0));
      t[kRObstacle] = static_cast<float>(
          rc.w_obstacle * obstacle_reward(s.vel[i], force, clearance, rc.safe_distance_m));
      const double ferr = (s.pos[i] - slot(i)).norm() / cfg_.formation.spacing_m;
      t[kRFormation] = static_cast<float>(-rc.w_formation * std::min(ferr, 2.0));
      t[kRProgress] = static_cast<float>(rc.w_progress * (s.goal_dist_m[ui] - dist) / (vmax * dt));
      t[kRTime] = static_cast<float>(-rc.time_penalty);
      if (s.just_finished[i]) {
        if (s.status[i] == UavStatus::kDone) t[kRGoal] = static_cast<float>(rc.goal_bonus);
        if (s.status[i] == UavStatus::kCrashed) t[kRCrash] = static_cast<float>(-rc.crash_penalty);
      }
    }
    s.goal_dist_m[ui] = dist;
    float r = 0;
    for (int k = 0; k < kNumRewardTerms; ++k) r += t[k];
    s.reward[ui] = r;
  }
}

void World::write_global_state() {
  const WorldState& s = state_;
  const double vmax = cfg_.airframe.max_speed();
  const double len = std::max(1.0, cfg_.scenario.length_m);
  const double wmax = cfg_.airframe.max_angular_rate();
  const Vector3d centre = swarm_centre();
  float* g = gstate_.data();
  for (int i = 0; i < n_; ++i) {
    const auto ui = static_cast<size_t>(i);
    float* e = g + ui * ObsLayout::kGlobalPerUav;
    const Vector3d to_goal = (final_goal(i) - s.pos[i]) / len;
    const Vector3d ferr = (s.pos[i] - (centre + offsets_[ui])) / cfg_.formation.spacing_m;
    const Vector3d obst = nearest_[ui].obstacle >= 0
                              ? Vector3d((nearest_[ui].closest - s.pos[i]) / cfg_.sensor.range_m)
                              : Vector3d::Zero();
    for (int a = 0; a < 3; ++a) {
      e[a] = clip(to_goal(a), -2, 2);
      e[3 + a] = clip(ferr(a), -5, 5);
      e[6 + a] = clip(s.vel[i](a) / vmax, -3, 3);
      e[9 + a] = static_cast<float>(s.rpy[i](a));
      e[12 + a] = clip(s.omega[i](a) / wmax, -5, 5);
      e[15 + a] = static_cast<float>(obst(a));
    }
    e[18] = s.status[i] == UavStatus::kFlying;
    e[19] = s.status[i] == UavStatus::kDone;
    e[20] = s.status[i] == UavStatus::kCrashed;
  }
  g[ObsLayout::kGlobalPerUav * n_] = static_cast<float>(s.time_s / cfg_.episode.time_limit_s);
}

Observation World::observation(int uav) const {
  const size_t d = static_cast<size_t>(layout_.size);
  return Observation{std::span<const float>(obs_.data() + static_cast<size_t>(uav) * d, d),
                     views_[static_cast<size_t>(uav)]};
}

}  // namespace coadm::sim
