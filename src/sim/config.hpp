// World configuration: plain structs with defaults and units, loaded from
// YAML (configs/scenarios/*.yaml) and validated once at load. Defaults that
// depend on the airframe (scene size, formation spacing, sensing range) come
// from default_world_config(airframe, scenario); YAML keys override them.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <vector>

#include "sim/airframe.hpp"
#include "sim/formation.hpp"

namespace coadm::sim {

enum class ScenarioType { kForest, kMine, kRuins, kOpen };
const char* to_string(ScenarioType t);
ScenarioType scenario_type_from_string(const std::string& s);  // throws UserError

// An obstacle given explicitly in a config file.
struct ObstacleSpec {
  std::string shape;              // cylinder | box | sphere | mesh
  Eigen::Vector3d position{0, 0, 0};  // cylinder base centre, box/sphere centre, mesh offset [m]
  double radius_m = 0.5;          // cylinder, sphere
  double height_m = 10.0;         // cylinder
  Eigen::Vector3d size_m{1, 1, 1};  // box full size [m]
  double yaw_deg = 0.0;           // box
  std::string file;               // mesh (.obj), relative to the config file
  double threat_margin_m = -1.0;  // < 0: the scenario's default margin
};

struct ScenarioConfig {
  ScenarioType type = ScenarioType::kForest;
  int obstacles = 30;              // N_obs (the paper sweeps 10..50)
  double density_per_1000m2 = 0;   // > 0 overrides `obstacles` by area
  double length_m = 80.0;          // start -> goal distance along +x [m]
  double width_m = 30.0;           // corridor width [m]
  double altitude_m = 10.0;        // flight altitude of start and goal [m]
  double min_radius_m = 0.3;       // obstacle size range (cylinder/sphere radius,
  double max_radius_m = 0.8;       //   half box size) [m]
  double min_gap_m = 2.0;          // min surface gap between generated obstacles [m]
  double threat_margin_m = 0.5;    // threat radius = geometry + margin [m]
  double clear_margin_m = 3.0;     // start/goal clear radius = formation radius + this [m]
  double tunnel_height_m = 16.0;   // mine: ceiling height [m]
  // Lateral half-width of the flight area [m]: keep-out walls stand along
  // both sides at |y| = geofence_m, sensed and avoided as obstacles, and a UAV
  // that touches one has crashed (cause "geofence"), so the obstacles cannot be
  // flown around. < 0: the default, width_m / 2 + max_radius_m + min_gap_m
  // for the forest and the ruins, none for the mine (it has its own walls) and
  // the open field; 0: none (the open flanks of results before 2026-12-22).
  double geofence_m = -1.0;
  // How tall the forest's trunks are. "ceiling" (the default): every trunk
  // rises to the flight area's top (the airframe's maximum altitude + 2 x
  // altitude_m, as the geofence walls), so a tree is flown around, never over.
  // "drawn": altitude_m x U(1.6, 2.4), 16-24 m for the multi-rotor, which a
  // swarm can climb over (the world of results before 2026-12-22 08:00). The
  // same seed places the same trunks either way.
  std::string tree_height = "ceiling";
  std::vector<Eigen::Vector3d> waypoints;  // intermediate formation centres [m]
  std::vector<ObstacleSpec> extra;         // explicit obstacles
};

// The flight area's lateral half-width a scenario config resolves to
// (ScenarioConfig::geofence_m; 0: unbounded) [m].
double geofence_half_width(const ScenarioConfig& s);


enum class DoneMode { kAuto, kHold, kLoiter, kRemove };
const char* to_string(DoneMode m);

struct EpisodeConfig {
  int n_uav = 7;
  double sim_dt_s = 0.01;        // Table 4 simulation_stepsize
  double decision_dt_s = 0.1;    // must be a whole multiple of sim_dt_s
  double time_limit_s = 90.0;
  bool end_on_crash = false;     // false: a crashed UAV stops, the others go on
  DoneMode done_mode = DoneMode::kAuto;  // auto: hold (multi-rotor), remove (fixed-wing)
  double goal_radius_m = 1.0;    // a UAV is done within this of its goal slot
  double waypoint_radius_m = 3.0;  // the swarm moves on when its centre is this close
  double record_dt_s = 0.1;      // trajectory sampling period
  double start_jitter_m = 0.0;   // UAVs start at their slot + a random horizontal offset
                                 // up to this (seeded per episode; a perturbed formation)
};

struct NoiseConfig {
  bool enabled = false;
  bool randomize_per_episode = false;  // scale all sigmas by U(0, 1) per episode
  double pos_sigma_m = 0.05;
  double vel_sigma_mps = 0.05;
  double att_sigma_rad = 0.01;
  double rate_sigma_rps = 0.01;
  double range_sigma_m = 0.05;
};

struct SensorConfig {
  int ring_rays = 16;          // horizontal ring
  int tilted_rings = 2;        // rings tilted up and down (0, 1 = down only, 2)
  int tilted_ring_rays = 8;
  double tilt_deg = 30.0;
  double range_m = 10.0;       // range finder and obstacle sensing range [m]
  int max_neighbours = 6;      // k nearest neighbours in the observation
  int obstacle_features = 4;   // nearest sensed obstacles in the observation (closest
                               // point and clearance each; the local map of a range sensor)
  NoiseConfig noise;
};

struct CommConfig {
  double range_m = 15.0;       // epsilon: neighbours closer than this communicate [m]
  int latency_decisions = 0;   // neighbour data is this many decision periods old
  double packet_loss = 0.0;    // probability a neighbour message is dropped
  double max_age_s = 1.0;      // held neighbour data older than this is dropped
};

// Weights and constants of the per-UAV reward (Eq. 6 plus formation, goal,
// progress and crash terms); see sim/reward.hpp for the formulas.
struct RewardConfig {
  double w_speed = 0.1;        // R_v
  double w_angular = 0.05;     // R_w
  double w_obstacle = 0.2;     // R_o
  double w_formation = 0.05;   // formation error term (small: a dispersed swarm's error must not
                               // outweigh the progress a UAV can make on its own)
  double w_progress = 1.0;     // progress toward the goal slot
  double progress_speed_frac = 1.0;  // progress counts up to this fraction of the top speed
                                     // (1: all of it; below 1 a faster flight earns no more)
  double goal_bonus = 10.0;    // once, on reaching the goal slot
  double crash_penalty = 20.0; // once, on a crash (subtracted)
  double time_penalty = 0.01;  // per decision while flying (subtracted)
  double optimal_speed_frac = 0.8;  // v_opt = this * max speed
  bool speed_velocity = false;      // speed term on the velocity: |v - v*| with v* pointing at the goal
                                    // slot (YAML speed_term: velocity); false: on speeds, ||v| - |v*||
  double safe_distance_m = 1.0;     // c0: minimum safe distance to obstacles/UAVs
  double attraction_gain = 1.0;     // eta
  double repulsion_gain = 1.0;      // beta
  double influence_distance_m = 4.0;  // d0
  double goal_exponent = 1.0;       // rho
  // Swarm-level terms of the team reward (sim/reward.hpp team_reward_terms):
  // what no single UAV's reward holds, so the team reward exceeds the UAVs'
  // own and the credit allocation (Section 3.5) has a surplus to split.
  double w_team_formation = 0.1;    // per decision: -w (1 - SSIM) of the swarm's pairwise distances
  double w_team_conflict = 0.3;     // per decision: -w sum over UAV pairs of min(1, max(0, (c0 - gap) / c0))
  double team_arrival_bonus = 10.0; // once, when the whole swarm has reached its goals
  double team_crash_penalty = 0.0;  // once per UAV crash (subtracted): the swarm's lost success,
                                    // on top of the UAV's own crash_penalty
};

struct WorldConfig {
  AirframeParams airframe = multirotor_preset();
  ScenarioConfig scenario;
  FormationConfig formation;
  EpisodeConfig episode;
  SensorConfig sensor;
  CommConfig comm;
  RewardConfig reward;
  std::string source = "(defaults)";  // file the config came from, for messages
};

// Defaults scaled to the airframe: the fixed-wing flies faster, turns wider
// and so gets a larger scene, spacing (10 m) and sensing range.
WorldConfig default_world_config(AirframeType airframe, ScenarioType scenario);

// Loads a world YAML onto default_world_config(airframe, its scenario.type).
// Throws ConfigError naming file, key and value; validates the result.
WorldConfig load_world_config(const std::string& file, const AirframeParams& airframe);

// Cross-field checks (decision period a multiple of the step, slot count,
// start/goal clear of explicit obstacles, ...). `source` names the origin in
// messages (a file or "command line").
void validate(const WorldConfig& c, const std::string& source);

// Whether a --uav / --scenario argument names a YAML file (ends in .yaml or
// .yml, or has a '/') rather than a built-in preset.
bool is_yaml_path(const std::string& s);

// The world of a command line: uav is multirotor | fixedwing | airframe YAML,
// scenario is forest | mine | ruins | open | world YAML; obstacles >= 0
// overrides the generated obstacle count. Validated.
WorldConfig resolve_world_config(const std::string& uav, const std::string& scenario,
                                 int obstacles = -1);

// Simulation steps per decision (decision_dt / sim_dt, validated integer).
int substeps(const EpisodeConfig& e);

}  // namespace coadm::sim
