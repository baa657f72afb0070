#include <filesystem>

#include "cli/commands.hpp"
#include "core/error.hpp"

namespace coadm::cli {

CLI::Validator seed_check() {
  return CLI::Validator(
      [](const std::string& v) -> std::string {
        if (v.empty() || v.find_first_not_of("0123456789") != std::string::npos) {
          return "a seed is a non-negative integer, got '" + v + "'";
        }
        return "";
      },
      "SEED");
}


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
  return sim::resolve_world_config(uav, scenario, obstacles);
}

}  // namespace coadm::cli
