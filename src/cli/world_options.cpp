#include <filesystem>

#include "cli/commands.hpp"
#include "core/error.hpp"

namespace coadm::cli {

namespace {
bool is_yaml_path(const std::string& s) {
  return s.ends_with(".yaml") || s.ends_with(".yml") || s.find('/') != std::string::npos;
}
}  // namespace

void WorldOptions::add_to(CLI::App& cmd) {
  cmd.add_option("--uav", uav,
                 "airframe: multirotor, fixedwing, or an airframe YAML (configs/airframes/)")
      ->capture_default_str();
  cmd.add_option("--scenario", scenario,
                 "scenario: forest, mine, ruins, open, or a world YAML (configs/scenarios/)")
      ->capture_default_str();
  cmd.add_option("--obstacles", obstacles, "number of generated obstacles (overrides the scenario)")
      ->check(CLI::Range(0, 100000));
}

sim::WorldConfig WorldOptions::resolve() const {
  const sim::AirframeParams airframe =
      is_yaml_path(uav) ? sim::load_airframe(uav)
                        : sim::airframe_preset(sim::airframe_type_from_string(uav));
  sim::WorldConfig c = is_yaml_path(scenario)
                           ? sim::load_world_config(scenario, airframe)
                           : sim::default_world_config(airframe.type,
                                                       sim::scenario_type_from_string(scenario));
  c.airframe = airframe;
  if (obstacles >= 0) {
    c.scenario.obstacles = obstacles;
    c.scenario.density_per_1000m2 = 0;
  }
  sim::validate(c, "command line");
  return c;
}

}  // namespace coadm::cli
