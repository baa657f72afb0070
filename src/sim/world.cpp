#include "sim/world.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "core/error.hpp"
#include "sim/actions.hpp"
#include "sim/parking.hpp"
#include "sim/reward_input.hpp"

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
    case CrashCause::kGeofence: return "geofence";
  }
  return "?";
}

const std::vector<std::string>& crash_cause_names() {
  static const std::vector<std::string> names = [] {
    std::vector<std::string> v;
    for (int c = 1; c < kNumCrashCauses; ++c) v.emplace_back(to_string(static_cast<CrashCause>(c)));
    return v;
  }();
  return names;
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
  s.centre_estimate.resize(un);
  s.waypoint.resize(un);
  s.action.resize(un * kActionDim);
  s.reward.resize(un);
  s.reward_terms.resize(un * kNumRewardTerms);
  s.just_finished.resize(un);
  s.clearance_m.assign(un, std::numeric_limits<double>::infinity());
  s.events.reserve(2 * un);
  obs_own_.resize(un * static_cast<size_t>(layout_.size));
  gstate_own_.resize(static_cast<size_t>(layout_.global_size));
  obs_ = obs_own_;
  gstate_ = gstate_own_;
  comm_ = std::make_unique<CommNetwork>(cfg_.comm, n_);
  sensing_ = std::make_unique<Sensing>(cfg_, layout_, n_);
  linked_.resize(un);
  scratch_others_.reserve(un);
  team_present_.resize(un);
  team_crashed_.resize(un);
  team_x_.resize(un * (un - 1) / 2 + 1);
  team_y_.resize(un * (un - 1) / 2 + 1);
  global_in_.resize(un);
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
  std::fill(s.waypoint.begin(), s.waypoint.end(), 0);
  s.end = EpisodeEnd::kRunning;
  s.events.clear();
  s.bad_actions = 0;
  s.numerical_failures = 0;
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
  s.team_reward = 0.0f;
  s.team_terms.fill(0.0f);
  std::fill(s.clearance_m.begin(), s.clearance_m.end(), std::numeric_limits<double>::infinity());
  comm_->reset();
  update_comm();
  sense_all(false);
  write_global_state();
  if (sanitize_outputs() > 0) {
    ++s.numerical_failures;
    ++numerical_failures_;
  }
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

bool World::diverged(int i) const {
  const WorldState& s = state_;
  const bool att_ok = mr_model_
                          ? s.mr[i].att.coeffs().allFinite()
                          : std::isfinite(s.fw[i].bank) && std::isfinite(s.fw[i].gamma) &&
                                std::isfinite(s.fw[i].heading) && std::isfinite(s.fw[i].airspeed);
  return !s.pos[i].allFinite() || !s.vel[i].allFinite() || !s.omega[i].allFinite() || !att_ok ||
         s.pos[i].norm() > 1e7;
}

void World::numerical_failure(int i, const Vector3d& last_pos) {
  WorldState& s = state_;
  const auto ui = static_cast<size_t>(i);
  // Freeze the UAV, at rest and level, at its last finite position.
  const Vector3d p = last_pos.allFinite() && last_pos.norm() <= 1e7
                         ? last_pos
                         : Vector3d(scenario_->start + offsets_[ui]);
  const double heading = scenario_->heading;
  if (mr_model_) {
    s.mr[ui] = multirotor_hover_state(*mr_model_, p, heading);
    s.mrc[ui] = MultirotorControllerState{heading, Vector3d::Zero()};
  } else {
    const FixedWingParams& fp = cfg_.airframe.fixedwing;
    s.fw[ui] = FixedWingState{p, fp.min_speed_mps, heading, 0.0, 0.0};
  }
  sync_kinematics(i, true);
  s.omega[ui].setZero();
  s.status[ui] = UavStatus::kCrashed;
  s.cause[ui] = CrashCause::kNumerical;
  s.done_time_s[ui] = s.time_s;
  s.just_finished[ui] = 1;
  s.events.push_back({s.time_s, i, UavStatus::kCrashed, CrashCause::kNumerical});
  ++s.numerical_failures;
  ++numerical_failures_;
}

int World::sanitize_outputs() {
  int bad = 0;
  auto fix = [&bad](std::span<float> xs) {
    for (float& x : xs) {
      if (!std::isfinite(x)) {
        x = 0.0f;
        ++bad;
      }
    }
  };
  fix(obs_);
  fix(gstate_);
  fix(state_.reward);
  fix(state_.reward_terms);
  fix(state_.team_terms);
  if (!std::isfinite(state_.team_reward)) {
    state_.team_reward = 0.0f;
    ++bad;
  }
  return bad;
}

void World::set_obstacle_count(int obstacles) {
  if (obstacles < 0) throw UserError("obstacle count must be >= 0, got " + std::to_string(obstacles));
  cfg_.scenario.obstacles = obstacles;
}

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
      LocalView truth = sensing_->view(i);
      truth.pos = s.pos[i];
      truth.vel = s.vel[i];
      truth.rpy = s.rpy[i];
      truth.airspeed = mr_model_ ? s.vel[i].norm() : s.fw[i].airspeed;
      parked_action(truth, final_goal(i), a);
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
    if (diverged(i)) {  // numerical blow-up: frozen, and the episode ends below
      numerical_failure(i, before);
      continue;
    }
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
  if (s.numerical_failures > 0) {
    s.end = EpisodeEnd::kCrash;  // a blow-up always ends the episode
  } else if (all_done) {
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
  if (p.z() < half_height) {
    cause = CrashCause::kGround;
  } else if (p.z() > cfg_.airframe.max_altitude()) {
    cause = CrashCause::kAltitude;
  } else if (scenario_->geofence_m > 0 &&
             std::abs(p.y()) + cfg_.airframe.body_radius() >= scenario_->geofence_m) {
    cause = CrashCause::kGeofence;  // touched the flight area's side wall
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
  const bool final_target = s.waypoint[i] + 1 == static_cast<int>(scenario_->waypoints.size());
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
  update_comm();
  sense_all(true);
  compute_rewards();
  write_global_state();
  // Nothing non-finite leaves the world: such a value counts as a blow-up.
  if (sanitize_outputs() > 0) {
    ++s.numerical_failures;
    ++numerical_failures_;
    s.end = EpisodeEnd::kCrash;
  }
  if (observer_) observer_->on_decision(*this);
}

void World::update_comm() {
  const WorldState& s = state_;
  for (int i = 0; i < n_; ++i) {
    const bool removed = s.status[i] == UavStatus::kDone && done_mode_ == DoneMode::kRemove;
    linked_[static_cast<size_t>(i)] = s.status[i] != UavStatus::kCrashed && !removed ? 1 : 0;
  }
  comm_->exchange(s.pos, s.vel, linked_, s.time_s, cfg_.sensor.noise, s.noise_scale, noise_rng_);
}

void World::sense_all(bool advance_waypoint) {
  const auto d = static_cast<size_t>(layout_.size);
  for (int i = 0; i < n_; ++i) {
    sensing_->sense(i, advance_waypoint, state_, *scenario_, offsets_, *comm_, noise_rng_,
                    obs_.subspan(static_cast<size_t>(i) * d, d));
  }
}

void World::compute_rewards() {
  WorldState& s = state_;
  for (int i = 0; i < n_; ++i) {
    const auto ui = static_cast<size_t>(i);
    std::span<float> t(&s.reward_terms[ui * kNumRewardTerms], kNumRewardTerms);
    const double dist = (final_goal(i) - s.pos[i]).norm();
    if (s.status[i] == UavStatus::kFlying || s.just_finished[i]) {
      RewardInput in = reward_input(*this, i, s.goal_dist_m[ui], scratch_others_);
      in.arrived = s.just_finished[i] && s.status[i] == UavStatus::kDone;
      in.crashed = s.just_finished[i] && s.status[i] == UavStatus::kCrashed;
      s.clearance_m[ui] = reward_terms(in, cfg_, t);
    } else {
      // Not flying during this decision: no reward and no near miss (the
      // replay's danger flag).
      std::fill(t.begin(), t.end(), 0.0f);
      s.clearance_m[ui] = std::numeric_limits<double>::infinity();
    }
    s.goal_dist_m[ui] = dist;
    s.reward[ui] = reward_total(t);
  }
  // Swarm-level terms: formation shape, UAV-UAV conflicts, the swarm's arrival.
  bool any_finished = false, all_done = true;
  for (int i = 0; i < n_; ++i) {
    const auto ui = static_cast<size_t>(i);
    team_present_[ui] = uav_present(i) || s.just_finished[ui] ? 1 : 0;
    team_crashed_[ui] = s.status[ui] == UavStatus::kCrashed ? 1 : 0;
    any_finished |= s.just_finished[ui] != 0;
    all_done &= s.status[ui] == UavStatus::kDone;
  }
  TeamRewardInput team;
  team.pos = s.pos;
  team.offsets = offsets_;
  team.present = team_present_;
  team.crashed = team_crashed_;
  team.swarm_arrived = all_done && any_finished;
  s.team_reward = static_cast<float>(team_reward_terms(team, cfg_, s.team_terms, team_x_, team_y_));
}

void World::write_global_state() {
  const WorldState& s = state_;
  const Vector3d centre = swarm_centre();  // ground truth: the critic may know it
  for (int i = 0; i < n_; ++i) {
    const auto ui = static_cast<size_t>(i);
    GlobalUavState& g = global_in_[ui];
    g.pos = s.pos[i];
    g.vel = s.vel[i];
    g.rpy = s.rpy[i];
    g.omega = s.omega[i];
    g.final_goal = final_goal(i);
    g.slot = centre + offsets_[ui];
    g.obstacle_sensed = sensing_->nearest(i).obstacle >= 0;
    g.obstacle_point = sensing_->nearest(i).closest;
    g.flying = s.status[i] == UavStatus::kFlying;
    g.done = s.status[i] == UavStatus::kDone;
    g.crashed = s.status[i] == UavStatus::kCrashed;
  }
  encode_global_state(global_in_, s.time_s, cfg_, layout_, gstate_);
}

Observation World::observation(int uav) const {
  const size_t d = static_cast<size_t>(layout_.size);
  return Observation{std::span<const float>(obs_.data() + static_cast<size_t>(uav) * d, d),
                     sensing_->view(uav)};
}

}  // namespace coadm::sim
