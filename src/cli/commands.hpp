// Subcommands of the `coadm` binary. Each add_* registers its options and a
// callback on the app; errors in user input throw coadm::UserError, which
// main() reports with exit code 2.
#pragma once

#include <CLI/CLI.hpp>
#include <string>

#include "sim/config.hpp"

namespace coadm::cli {

// The check of every seed option: a non-negative integer (a leading minus
// would otherwise wrap around to 2^64 - 1).
CLI::Validator seed_check();

void add_sim_command(CLI::App& app);
void add_describe_obs_command(CLI::App& app);
void add_check_config_command(CLI::App& app);
void add_traj_command(CLI::App& app);
void add_metrics_command(CLI::App& app);
void add_train_command(CLI::App& app);
void add_experiment_command(CLI::App& app);
// The end-edge-cloud roles (cmd_edgecloud.cpp, cmd_launch.cpp).
void add_cloud_command(CLI::App& app);
void add_edge_command(CLI::App& app);
void add_launch_command(CLI::App& app);
// Flies a swarm with one onboard module instance per UAV (cmd_fly.cpp).
void add_fly_command(CLI::App& app);
// Replays trajectories in 3-D in the browser (cmd_view.cpp).
void add_view_command(CLI::App& app);
// command_line is recorded in the report.
void add_eval_command(CLI::App& app, const std::string& command_line);

// Draws a trajectory file as PNG beside it (scripts/plot_trajectory.py);
// returns false (and logs a warning) if plotting is not available.
bool plot_trajectory(const std::string& traj);

// --uav NAME|FILE.yaml and --scenario NAME|FILE.yaml to a world config, with
// the optional overrides applied and validated.
struct WorldOptions {
  std::string uav = "multirotor";
  std::string scenario = "forest";
  int obstacles = -1;  // -1: keep the scenario's count
  void add_to(CLI::App& cmd);
  sim::WorldConfig resolve() const;
};

}  // namespace coadm::cli
