#include "sim/config.hpp"

#include <cmath>
#include <filesystem>
#include <fmt/format.h>

#include "core/error.hpp"
#include "core/yaml.hpp"

namespace coadm::sim {

const char* to_string(ScenarioType t) {
  switch (t) {
    case ScenarioType::kForest: return "forest";
    case ScenarioType::kMine: return "mine";
    case ScenarioType::kRuins: return "ruins";
    case ScenarioType::kOpen: return "open";
  }
  return "?";
}

ScenarioType scenario_type_from_string(const std::string& s) {
  if (s == "forest") return ScenarioType::kForest;
  if (s == "mine") return ScenarioType::kMine;
  if (s == "ruins") return ScenarioType::kRuins;
  if (s == "open") return ScenarioType::kOpen;
  throw UserError("unknown scenario '" + s + "' (expected forest, mine, ruins or open)");
}

const char* to_string(DoneMode m) {
  switch (m) {
    case DoneMode::kAuto: return "auto";
    case DoneMode::kHold: return "hold";
    case DoneMode::kLoiter: return "loiter";
    case DoneMode::kRemove: return "remove";
  }
  return "?";
}

int substeps(const EpisodeConfig& e) {
  return static_cast<int>(std::lround(e.decision_dt_s / e.sim_dt_s));
}

WorldConfig default_world_config(AirframeType airframe, ScenarioType scenario) {
  WorldConfig c;
  c.airframe = airframe_preset(airframe);
  c.scenario.type = scenario;
  if (airframe == AirframeType::kFixedWing) {
    // Scene scaled to the fixed-wing: 8.3 m/s, turn radius 14-19 m, 10 m spacing.
    c.formation.spacing_m = 10.0;
    c.scenario.length_m = 320.0;
    c.scenario.width_m = 120.0;
    c.scenario.altitude_m = 40.0;
    c.scenario.min_radius_m = 0.5;
    c.scenario.max_radius_m = 2.0;
    c.scenario.min_gap_m = 12.0;
    c.scenario.threat_margin_m = 3.0;
    c.scenario.clear_margin_m = 15.0;
    c.scenario.tunnel_height_m = 70.0;
    c.episode.time_limit_s = 150.0;
    c.episode.goal_radius_m = 6.0;
    c.episode.waypoint_radius_m = 15.0;
    c.sensor.range_m = 40.0;
    c.comm.range_m = 60.0;
    c.reward.safe_distance_m = 5.0;
    c.reward.influence_distance_m = 20.0;
  }
  if (scenario == ScenarioType::kOpen) c.scenario.obstacles = 0;
  if (scenario == ScenarioType::kRuins) {
    c.scenario.min_radius_m *= 2.0;  // debris blocks are larger than trunks
    c.scenario.max_radius_m *= 3.0;
  }
  if (scenario == ScenarioType::kMine) c.scenario.width_m *= 0.7;
  return c;
}

double geofence_half_width(const ScenarioConfig& s) {
  if (s.geofence_m >= 0) return s.geofence_m;
  const bool bounded = s.type == ScenarioType::kForest || s.type == ScenarioType::kRuins;
  return bounded ? 0.5 * s.width_m + s.max_radius_m + s.min_gap_m : 0.0;
}

namespace {

// Physical bounds of the world's keys: far beyond any scene this simulator is
// for, tight enough that a typo (1e30 for 30) is refused by name instead of
// allocating a grid the size of a continent or overflowing a reward.
constexpr double kMaxSceneM = 100000;   // scene lengths, ranges, geofence [m]
constexpr double kMaxHeightM = 10000;   // altitudes, obstacle heights [m]
constexpr double kMaxObstacleM = 1000;  // radii, gaps, margins, spacing, noise [m]
constexpr double kMaxTimeS = 1e6;       // episode time limit, message age [s]
constexpr double kMaxDensity = 1000;    // obstacles per 1000 m2
constexpr Range kWeight{-1e6, 1e6};     // reward weights and bonuses

void read_vec3(YamlMap& m, const std::string& key, Eigen::Vector3d& v) {
  if (!m.has(key)) return;
  std::array<double, 3> a{};
  m.get(key, a);
  v = {a[0], a[1], a[2]};
}

void read_scenario(YamlMap m, ScenarioConfig& s, const std::string& dir) {
  std::string type = to_string(s.type);
  m.get_choice("type", type, {"forest", "mine", "ruins", "open"});
  m.get("obstacles", s.obstacles, Range{0, 100000});
  m.get("density_per_1000m2", s.density_per_1000m2, NonNegative{kMaxDensity});
  m.get("length_m", s.length_m, Positive{kMaxSceneM});
  m.get("width_m", s.width_m, Positive{kMaxSceneM});
  m.get("altitude_m", s.altitude_m, Positive{kMaxHeightM});
  m.get("min_radius_m", s.min_radius_m, Positive{kMaxObstacleM});
  m.get("max_radius_m", s.max_radius_m, Positive{kMaxObstacleM});
  if (s.max_radius_m < s.min_radius_m) m.fail("max_radius_m", "must be >= min_radius_m");
  m.get("min_gap_m", s.min_gap_m, NonNegative{kMaxObstacleM});
  m.get("threat_margin_m", s.threat_margin_m, NonNegative{kMaxObstacleM});
  m.get("clear_margin_m", s.clear_margin_m, NonNegative{kMaxObstacleM});
  m.get("tunnel_height_m", s.tunnel_height_m, Positive{kMaxHeightM});
  m.get("geofence_m", s.geofence_m, NonNegative{kMaxSceneM});
  m.get_choice("tree_height", s.tree_height, {"ceiling", "drawn"});
  for (auto& wp : m.child_list("waypoints")) {
    Eigen::Vector3d p;
    read_vec3(wp, "position", p);
    if (!wp.has("position")) wp.fail("position", "a waypoint needs position: [x, y, z]");
    wp.finish();
    s.waypoints.push_back(p);
  }
  for (auto& om : m.child_list("extra_obstacles")) {
    ObstacleSpec o;
    om.get_choice("shape", o.shape, {"cylinder", "box", "sphere", "mesh"});
    if (o.shape.empty()) om.fail("shape", "required: cylinder, box, sphere or mesh");
    read_vec3(om, "position", o.position);
    om.get("radius_m", o.radius_m, Positive{kMaxObstacleM});
    om.get("height_m", o.height_m, Positive{kMaxHeightM});
    read_vec3(om, "size_m", o.size_m);
    if (!(o.size_m.array() > 0).all()) om.fail("size_m", "every component must be positive");
    om.get("yaw_deg", o.yaw_deg);
    om.get("file", o.file);
    om.get("threat_margin_m", o.threat_margin_m, NonNegative{kMaxObstacleM});
    if (o.shape == "mesh") {
      if (o.file.empty()) om.fail("file", "a mesh obstacle needs file: PATH.obj");
      std::filesystem::path p(o.file);
      if (p.is_relative()) p = std::filesystem::path(dir) / p;
      if (!std::filesystem::is_regular_file(p)) om.fail("file", "mesh file not found: " + p.string());
      o.file = p.string();
    }
    om.finish();
    s.extra.push_back(o);
  }
  m.finish();
  s.type = scenario_type_from_string(type);
}

void read_formation(YamlMap m, FormationConfig& f) {
  std::string shape = to_string(f.shape);
  m.get_choice("shape", shape, {"hexagon", "line", "v", "grid", "custom"});
  m.get("spacing_m", f.spacing_m, Positive{kMaxObstacleM});
  for (auto& sm : m.child_list("slots")) {
    Eigen::Vector3d p;
    if (!sm.has("offset")) sm.fail("offset", "a slot needs offset: [x, y, z]");
    read_vec3(sm, "offset", p);
    sm.finish();
    f.custom_slots.push_back(p);
  }
  m.finish();
  if (shape == "hexagon") f.shape = FormationShape::kHexagon;
  if (shape == "line") f.shape = FormationShape::kLine;
  if (shape == "v") f.shape = FormationShape::kV;
  if (shape == "grid") f.shape = FormationShape::kGrid;
  if (shape == "custom") f.shape = FormationShape::kCustom;
  if (!f.custom_slots.empty() && f.shape != FormationShape::kCustom) {
    m.fail("slots", "slots are only used with shape: custom");
  }
}

void read_episode(YamlMap m, EpisodeConfig& e) {
  m.get("n_uav", e.n_uav, Range{1, 64});
  m.get("sim_dt_s", e.sim_dt_s, Range{1e-4, 0.1});
  m.get("decision_dt_s", e.decision_dt_s, Positive{10.0});
  m.get("time_limit_s", e.time_limit_s, Positive{kMaxTimeS});
  m.get("end_on_crash", e.end_on_crash);
  std::string mode = to_string(e.done_mode);
  m.get_choice("done_mode", mode, {"auto", "hold", "loiter", "remove"});
  e.done_mode = mode == "hold"     ? DoneMode::kHold
                : mode == "loiter" ? DoneMode::kLoiter
                : mode == "remove" ? DoneMode::kRemove
                                   : DoneMode::kAuto;
  m.get("goal_radius_m", e.goal_radius_m, Positive{kMaxObstacleM});
  m.get("waypoint_radius_m", e.waypoint_radius_m, Positive{kMaxObstacleM});
  m.get("record_dt_s", e.record_dt_s, Positive{60.0});
  m.get("start_jitter_m", e.start_jitter_m, NonNegative{kMaxObstacleM});
  m.finish();
}

void read_sensor(YamlMap m, SensorConfig& s) {
  m.get("ring_rays", s.ring_rays, Range{0, 256});
  m.get("tilted_rings", s.tilted_rings, Range{0, 2});
  m.get("tilted_ring_rays", s.tilted_ring_rays, Range{0, 256});
  m.get("tilt_deg", s.tilt_deg, Range{1, 89});
  m.get("range_m", s.range_m, Positive{kMaxSceneM});
  m.get("max_neighbours", s.max_neighbours, Range{0, 63});
  m.get("obstacle_features", s.obstacle_features, Range{0, 64});
  YamlMap n = m.child("noise");
  n.get("enabled", s.noise.enabled);
  n.get("randomize_per_episode", s.noise.randomize_per_episode);
  n.get("pos_sigma_m", s.noise.pos_sigma_m, NonNegative{kMaxObstacleM});
  n.get("vel_sigma_mps", s.noise.vel_sigma_mps, NonNegative{kMaxObstacleM});
  n.get("att_sigma_rad", s.noise.att_sigma_rad, NonNegative{10.0});
  n.get("rate_sigma_rps", s.noise.rate_sigma_rps, NonNegative{100.0});
  n.get("range_sigma_m", s.noise.range_sigma_m, NonNegative{kMaxObstacleM});
  n.finish();
  m.finish();
}

void read_comm(YamlMap m, CommConfig& c) {
  m.get("range_m", c.range_m, Positive{kMaxSceneM});
  m.get("latency_decisions", c.latency_decisions, Range{0, 100});
  m.get("packet_loss", c.packet_loss, Range{0.0, 1.0});
  m.get("max_age_s", c.max_age_s, Positive{kMaxTimeS});
  m.finish();
}

void read_reward(YamlMap m, RewardConfig& r) {
  m.get("w_speed", r.w_speed, kWeight);
  m.get("w_angular", r.w_angular, kWeight);
  m.get("w_obstacle", r.w_obstacle, kWeight);
  m.get("w_formation", r.w_formation, kWeight);
  m.get("w_progress", r.w_progress, kWeight);
  m.get("progress_speed_frac", r.progress_speed_frac, Range{0.05, 1.0});
  m.get("goal_bonus", r.goal_bonus, kWeight);
  m.get("crash_penalty", r.crash_penalty, NonNegative{kWeight.hi});
  m.get("time_penalty", r.time_penalty, NonNegative{kWeight.hi});
  m.get("optimal_speed_frac", r.optimal_speed_frac, Range{0.05, 1.0});
  std::string speed_term = r.speed_velocity ? "velocity" : "speed";
  m.get_choice("speed_term", speed_term, {"speed", "velocity"});
  r.speed_velocity = speed_term == "velocity";
  m.get("safe_distance_m", r.safe_distance_m, Positive{kMaxObstacleM});
  m.get("attraction_gain", r.attraction_gain, NonNegative{kWeight.hi});
  m.get("repulsion_gain", r.repulsion_gain, NonNegative{kWeight.hi});
  m.get("influence_distance_m", r.influence_distance_m, Positive{kMaxObstacleM});
  m.get("goal_exponent", r.goal_exponent, Range{0.0, 4.0});
  m.get("w_team_formation", r.w_team_formation, NonNegative{kWeight.hi});
  m.get("w_team_conflict", r.w_team_conflict, NonNegative{kWeight.hi});
  m.get("team_arrival_bonus", r.team_arrival_bonus, NonNegative{kWeight.hi});
  m.get("team_crash_penalty", r.team_crash_penalty, NonNegative{kWeight.hi});
  m.finish();
}

}  // namespace

WorldConfig load_world_config(const std::string& file, const AirframeParams& airframe) {
  YamlMap root = YamlMap::load(file);
  // The scenario type picks the defaults, so read it first.
  ScenarioType type = ScenarioType::kForest;
  {
    YamlMap peek = root.child("scenario");
    std::string t = "forest";
    peek.get_choice("type", t, {"forest", "mine", "ruins", "open"});
    type = scenario_type_from_string(t);
  }
  WorldConfig c = default_world_config(airframe.type, type);
  c.airframe = airframe;
  c.source = file;
  const std::string dir = std::filesystem::path(file).parent_path().string();
  read_scenario(root.child("scenario"), c.scenario, dir);
  read_formation(root.child("formation"), c.formation);
  read_episode(root.child("episode"), c.episode);
  read_sensor(root.child("sensor"), c.sensor);
  read_comm(root.child("comm"), c.comm);
  read_reward(root.child("reward"), c.reward);
  std::string description;
  root.get("description", description);
  root.finish();
  validate(c, file);
  return c;
}

bool is_yaml_path(const std::string& s) {
  return s.ends_with(".yaml") || s.ends_with(".yml") || s.find('/') != std::string::npos;
}

WorldConfig resolve_world_config(const std::string& uav, const std::string& scenario,
                                 int obstacles) {
  const AirframeParams airframe =
      is_yaml_path(uav) ? load_airframe(uav) : airframe_preset(airframe_type_from_string(uav));
  WorldConfig c = is_yaml_path(scenario)
                      ? load_world_config(scenario, airframe)
                      : default_world_config(airframe.type, scenario_type_from_string(scenario));
  c.airframe = airframe;
  if (obstacles >= 0) {
    c.scenario.obstacles = obstacles;
    c.scenario.density_per_1000m2 = 0;
  }
  validate(c, "command line");
  return c;
}

void validate(const WorldConfig& c, const std::string& src) {
  auto fail = [&](const std::string& key, const std::string& value, const std::string& why) {
    throw ConfigError(src, key, value, why);
  };
  const EpisodeConfig& e = c.episode;
  const double ratio = e.decision_dt_s / e.sim_dt_s;
  if (std::abs(ratio - std::round(ratio)) > 1e-9 * std::max(1.0, ratio) || ratio < 0.5) {
    fail("episode.decision_dt_s", fmt::format("{}", e.decision_dt_s),
         fmt::format("decision period must be a whole multiple of sim_dt_s = {} s", e.sim_dt_s));
  }
  if (e.record_dt_s < e.decision_dt_s - 1e-12) {
    fail("episode.record_dt_s", fmt::format("{}", e.record_dt_s),
         "must be at least decision_dt_s (trajectories are sampled at decisions)");
  }
  const auto slots = formation_slots(c.formation, e.n_uav);
  if (c.formation.shape == FormationShape::kCustom &&
      static_cast<int>(c.formation.custom_slots.size()) != e.n_uav) {
    fail("formation.slots", std::to_string(c.formation.custom_slots.size()) + " slots",
         "slot count must equal episode.n_uav = " + std::to_string(e.n_uav));
  }
  const double body = c.airframe.body_radius();
  double min_slot_gap = 1e9;
  for (size_t i = 0; i < slots.size(); ++i) {
    for (size_t j = i + 1; j < slots.size(); ++j) {
      min_slot_gap = std::min(min_slot_gap, (slots[i] - slots[j]).norm());
      if ((slots[i] - slots[j]).norm() < 2.0 * body + 0.1) {
        fail("formation.spacing_m", fmt::format("{}", c.formation.spacing_m),
             fmt::format("slots {} and {} are closer than two body radii ({:.2f} m)", i, j,
                         2 * body));
      }
    }
  }
  if (e.start_jitter_m > 0 && 2.0 * e.start_jitter_m >= min_slot_gap - 2.0 * body - 0.1) {
    fail("episode.start_jitter_m", fmt::format("{}", e.start_jitter_m),
         fmt::format("UAVs could start touching: keep it below {:.2f} m (half the slot gap minus "
                     "the bodies)", 0.5 * (min_slot_gap - 2.0 * body - 0.1)));
  }
  const ScenarioConfig& s = c.scenario;
  if (s.altitude_m + formation_radius(slots) >= c.airframe.max_altitude()) {
    fail("scenario.altitude_m", fmt::format("{}", s.altitude_m),
         fmt::format("must be below the airframe's max altitude {} m", c.airframe.max_altitude()));
  }
  if (s.altitude_m <= body + 0.5) {
    fail("scenario.altitude_m", fmt::format("{}", s.altitude_m), "too close to the ground");
  }
  // Explicit obstacles and the geofence must keep the start and goal areas clear.
  const double clear = formation_radius(slots) + s.clear_margin_m;
  const double fence = geofence_half_width(s);
  if (fence > 0 && fence <= clear) {
    fail("scenario.geofence_m", fmt::format("{}", fence),
         fmt::format("the flight area's walls would cut into the start and goal areas: keep it above "
                     "{:.2f} m (formation radius + clear_margin_m), or 0 for none", clear));
  }
  const Eigen::Vector3d start(0, 0, s.altitude_m), goal(s.length_m, 0, s.altitude_m);
  for (size_t i = 0; i < s.extra.size(); ++i) {
    const ObstacleSpec& o = s.extra[i];
    if (o.shape == "mesh") continue;  // checked against the built mesh in generate_scenario
    const double r = o.shape == "box" ? 0.5 * o.size_m.head<2>().norm() : o.radius_m;
    for (const auto& [name, p] : {std::pair{"start", start}, std::pair{"goal", goal}}) {
      const double dxy = (o.position - p).head<2>().norm();
      if (dxy < clear + r) {
        fail(fmt::format("scenario.extra_obstacles[{}].position", i),
             fmt::format("[{}, {}, {}]", o.position.x(), o.position.y(), o.position.z()),
             fmt::format("obstacle overlaps the {} area (clear radius {:.1f} m around [{}, {}, {}])",
                         name, clear, p.x(), p.y(), p.z()));
      }
    }
  }
  if (c.sensor.ring_rays + c.sensor.tilted_rings * c.sensor.tilted_ring_rays == 0) {
    fail("sensor.ring_rays", "0", "the range finder needs at least one ray");
  }
}

}  // namespace coadm::sim
