#include "sim/config.hpp"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "core/error.hpp"

namespace coadm::sim {

namespace fs = std::filesystem;

namespace {

std::string write_tmp(const std::string& name, const std::string& text) {
  const fs::path dir = fs::temp_directory_path() / "coadm_config_test";
  fs::create_directories(dir);
  const fs::path p = dir / name;
  std::ofstream(p) << text;
  return p.string();
}

// Loads a world config (or airframe when airframe=true); returns the error.
std::string world_error(const std::string& text) {
  const std::string f = write_tmp("w.yaml", text);
  try {
    load_world_config(f, multirotor_preset());
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.file(), f);
    return e.what();
  }
  return "";
}
std::string airframe_error(const std::string& text) {
  const std::string f = write_tmp("a.yaml", text);
  try {
    load_airframe(f);
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}
bool contains(const std::string& s, const std::string& sub) { return s.find(sub) != std::string::npos; }

}  // namespace

TEST(Config, RepositoryConfigsLoadAndMatchBuiltInDefaults) {
  const std::string root = COADM_SOURCE_DIR "/configs/";
  const AirframeParams mr = load_airframe(root + "airframes/multirotor.yaml");
  const AirframeParams fw = load_airframe(root + "airframes/fixedwing.yaml");
  EXPECT_EQ(mr.type, AirframeType::kMultirotor);
  EXPECT_DOUBLE_EQ(mr.multirotor.mass_kg, 1.05);
  EXPECT_NEAR(mr.multirotor.max_speed_mps, 15.0 / 3.6, 1e-12);
  EXPECT_NEAR(mr.multirotor.max_angular_rate_rps, 200.0 * kDegToRad, 1e-12);
  EXPECT_EQ(fw.type, AirframeType::kFixedWing);
  EXPECT_DOUBLE_EQ(fw.fixedwing.mass_kg, 3.2);
  EXPECT_DOUBLE_EQ(fw.fixedwing.drag_coefficient, 0.054);
  EXPECT_NEAR(fw.fixedwing.max_turn_rate_rps, 25.0 * kDegToRad, 1e-12);
  for (const char* name : {"forest", "mine", "ruins", "open"}) {
    const WorldConfig c = load_world_config(root + "scenarios/" + name + ".yaml", mr);
    const WorldConfig d = default_world_config(AirframeType::kMultirotor, scenario_type_from_string(name));
    EXPECT_EQ(c.scenario.type, d.scenario.type) << name;
    EXPECT_EQ(c.scenario.obstacles, d.scenario.obstacles) << name;
    EXPECT_EQ(c.episode.n_uav, 7) << name;
    EXPECT_DOUBLE_EQ(c.episode.decision_dt_s, 0.1) << name;
    EXPECT_DOUBLE_EQ(c.episode.sim_dt_s, 0.01) << name;
  }
}

TEST(Config, UnknownKeyNamesFileKeyAndValue) {
  const std::string e = world_error("scenario:\n  type: forest\n  obstacels: 30\n");
  EXPECT_TRUE(contains(e, "key 'scenario.obstacels' = '30': unknown key")) << e;
}

TEST(Config, WrongTypeNamesKeyAndValue) {
  const std::string e = world_error("episode:\n  time_limit_s: soon\n");
  EXPECT_TRUE(contains(e, "key 'episode.time_limit_s' = 'soon': expected a finite number")) << e;
}

TEST(Config, MissingFileIsAnError) {
  try {
    load_world_config("/nonexistent/world.yaml", multirotor_preset());
    FAIL() << "no error";
  } catch (const ConfigError& e) {
    EXPECT_TRUE(contains(e.what(), "/nonexistent/world.yaml")) << e.what();
    EXPECT_TRUE(contains(e.what(), "not found")) << e.what();
  }
}

TEST(Config, NonPositiveMassAndSpeedAreRejected) {
  EXPECT_TRUE(contains(airframe_error("type: multirotor\nmultirotor:\n  mass_kg: 0\n"),
                       "key 'multirotor.mass_kg' = '0': must be positive"));
  EXPECT_TRUE(contains(airframe_error("type: fixedwing\nfixedwing:\n  max_speed_kmh: -30\n"),
                       "key 'fixedwing.max_speed_kmh' = '-30': must be positive"));
  EXPECT_TRUE(contains(airframe_error("type: fixedwing\nfixedwing:\n  min_speed_mps: 9\n"),
                       "key 'fixedwing.min_speed_mps' = '9'"));
  EXPECT_TRUE(contains(airframe_error("type: helicopter\n"), "key 'type' = 'helicopter'"));
}

TEST(Config, DecisionPeriodMustBeWholeMultipleOfStep) {
  const std::string e = world_error("episode:\n  decision_dt_s: 0.105\n");
  EXPECT_TRUE(contains(e, "key 'episode.decision_dt_s' = '0.105'")) << e;
  EXPECT_TRUE(contains(e, "whole multiple")) << e;
  EXPECT_EQ(world_error("episode:\n  decision_dt_s: 0.05\n"), "");
}

TEST(Config, FormationSlotCountMustMatchUavCount) {
  const std::string e = world_error(
      "formation:\n  shape: custom\n  slots:\n    - {offset: [0, 0, 0]}\n    - {offset: [3, 0, 0]}\n");
  EXPECT_TRUE(contains(e, "key 'formation.slots' = '2 slots'")) << e;
  EXPECT_TRUE(contains(e, "n_uav = 7")) << e;
}

TEST(Config, ObstacleInStartAreaIsRejected) {
  const std::string e = world_error(
      "scenario:\n  extra_obstacles:\n    - {shape: cylinder, position: [1, 0, 0], radius_m: 0.5}\n");
  EXPECT_TRUE(contains(e, "key 'scenario.extra_obstacles[0].position' = '[1, 0, 0]'")) << e;
  EXPECT_TRUE(contains(e, "overlaps the start area")) << e;
  // The same obstacle mid-corridor is fine.
  EXPECT_EQ(world_error("scenario:\n  extra_obstacles:\n    - {shape: cylinder, position: [40, 0, 0]}\n"), "");
}

TEST(Config, GeofenceIntoTheStartAreaIsRejected) {
  // The default forest is bounded 2.8 m beyond its trees (15 + 0.8 + 2 m).
  EXPECT_DOUBLE_EQ(geofence_half_width(load_world_config(write_tmp("g.yaml", "scenario:\n  type: forest\n"),
                                                         multirotor_preset())
                                           .scenario),
                   17.8);
  const std::string e = world_error("scenario:\n  geofence_m: 5\n");
  EXPECT_TRUE(contains(e, "key 'scenario.geofence_m' = '5'")) << e;
  EXPECT_TRUE(contains(e, "cut into the start and goal areas")) << e;
  EXPECT_TRUE(contains(world_error("scenario:\n  geofence_m: -2\n"), "key 'scenario.geofence_m' = '-2'"));
  EXPECT_EQ(world_error("scenario:\n  geofence_m: 0\n"), "");   // unbounded
  EXPECT_EQ(world_error("scenario:\n  geofence_m: 25\n"), "");
  // The world of the results before the geofence: forest.yaml with open flanks.
  const std::string root = COADM_SOURCE_DIR "/configs/scenarios/";
  const WorldConfig open = load_world_config(root + "forest-open-flanks.yaml", multirotor_preset());
  const WorldConfig forest = load_world_config(root + "forest.yaml", multirotor_preset());
  EXPECT_EQ(geofence_half_width(open.scenario), 0.0);
  EXPECT_EQ(open.scenario.obstacles, forest.scenario.obstacles);
  EXPECT_EQ(open.scenario.width_m, forest.scenario.width_m);
  EXPECT_EQ(open.formation.shape, forest.formation.shape);
  // Those results' trunks could be flown over; so could the next ones'
  // (forest-overflyable.yaml); forest.yaml's reach the flight area's top.
  EXPECT_EQ(open.scenario.tree_height, "drawn");
  EXPECT_EQ(forest.scenario.tree_height, "ceiling");
  const WorldConfig over = load_world_config(root + "forest-overflyable.yaml", multirotor_preset());
  EXPECT_EQ(over.scenario.tree_height, "drawn");
  EXPECT_DOUBLE_EQ(geofence_half_width(over.scenario), geofence_half_width(forest.scenario));
  const std::string t = world_error("scenario:\n  tree_height: tallest\n");
  EXPECT_TRUE(contains(t, "scenario.tree_height")) << t;
  EXPECT_TRUE(contains(t, "tallest")) << t;
}

TEST(Config, OutOfRangeValuesNameTheirKey) {
  EXPECT_TRUE(contains(world_error("comm:\n  packet_loss: 1.5\n"), "key 'comm.packet_loss' = '1.5'"));
  EXPECT_TRUE(contains(world_error("scenario:\n  obstacles: -3\n"), "key 'scenario.obstacles' = '-3'"));
  EXPECT_TRUE(contains(world_error("formation:\n  spacing_m: 0.2\n"), "key 'formation.spacing_m' = '0.2'"));
  EXPECT_TRUE(contains(world_error("scenario:\n  type: swamp\n"), "key 'scenario.type' = 'swamp'"));
  EXPECT_TRUE(contains(world_error("reward:\n  progress_speed_frac: 1.5\n"),
                       "key 'reward.progress_speed_frac' = '1.5'"));
  EXPECT_TRUE(contains(world_error("reward:\n  team_crash_penalty: -1\n"),
                       "key 'reward.team_crash_penalty' = '-1'"));
  EXPECT_TRUE(contains(world_error("reward:\n  speed_term: heading\n"), "key 'reward.speed_term' = 'heading'"));
  // Finite but absurd: refused by name, not a continent-sized grid, a reward
  // that overflows to infinity or an episode that never ends (issue 23).
  EXPECT_TRUE(contains(world_error("scenario:\n  length_m: 1e300\n"), "key 'scenario.length_m' = '1e300': must be at most"));
  EXPECT_TRUE(contains(world_error("reward:\n  w_formation: 1e300\n"), "key 'reward.w_formation' = '1e300'"));
  EXPECT_TRUE(contains(world_error("episode:\n  time_limit_s: 1e308\n"), "key 'episode.time_limit_s' = '1e308'"));
  EXPECT_TRUE(contains(world_error("sensor:\n  range_m: 1e9\n"), "key 'sensor.range_m' = '1e9'"));
  EXPECT_TRUE(contains(airframe_error("type: multirotor\nmultirotor:\n  max_speed_kmh: 1e12\n"),
                       "key 'multirotor.max_speed_kmh' = '1e12': must be at most"));
}

// The lever arms' worlds (configs/scenarios/levers/) are forest.yaml with one
// lever's reward keys changed.
TEST(Config, LeverWorldsChangeOnlyTheirLeversRewardKeys) {
  const std::string root = COADM_SOURCE_DIR "/configs/scenarios/";
  const AirframeParams mr = multirotor_preset();
  const WorldConfig base = load_world_config(root + "forest.yaml", mr);
  const WorldConfig crash = load_world_config(root + "levers/forest-team-crash.yaml", mr);
  const WorldConfig cap = load_world_config(root + "levers/forest-progress-cap.yaml", mr);
  // The straight-approach arm: the cap, and the speed term's optimum at the
  // cap on the velocity (one lever: the fastest way to the goal is straight).
  const WorldConfig straight = load_world_config(root + "levers/forest-straight-approach.yaml", mr);
  EXPECT_FALSE(base.reward.speed_velocity);
  EXPECT_FALSE(cap.reward.speed_velocity);
  EXPECT_TRUE(straight.reward.speed_velocity);
  EXPECT_DOUBLE_EQ(straight.reward.progress_speed_frac, 0.85);
  EXPECT_DOUBLE_EQ(straight.reward.optimal_speed_frac, 0.85);
  EXPECT_DOUBLE_EQ(cap.reward.optimal_speed_frac, base.reward.optimal_speed_frac);
  EXPECT_DOUBLE_EQ(straight.reward.w_speed, base.reward.w_speed);
  EXPECT_DOUBLE_EQ(base.reward.team_crash_penalty, 0.0);
  EXPECT_DOUBLE_EQ(base.reward.progress_speed_frac, 1.0);
  EXPECT_DOUBLE_EQ(crash.reward.team_crash_penalty, 40.0);
  EXPECT_DOUBLE_EQ(crash.reward.progress_speed_frac, 1.0);
  EXPECT_DOUBLE_EQ(cap.reward.progress_speed_frac, 0.85);
  EXPECT_DOUBLE_EQ(cap.reward.team_crash_penalty, 0.0);
  for (const WorldConfig* c : {&crash, &cap, &straight}) {
    EXPECT_EQ(c->scenario.obstacles, base.scenario.obstacles);
    EXPECT_EQ(c->episode.n_uav, base.episode.n_uav);
    EXPECT_DOUBLE_EQ(c->reward.crash_penalty, base.reward.crash_penalty);
    EXPECT_DOUBLE_EQ(c->reward.w_progress, base.reward.w_progress);
  }
}

}  // namespace coadm::sim
