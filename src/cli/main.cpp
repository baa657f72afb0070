// coadm: cooperative obstacle avoidance for UAV swarms. One binary, one
// subcommand per job; `coadm --help` lists them.
#include <spdlog/spdlog.h>

#include <CLI/CLI.hpp>
#include <cstdio>
#include <exception>

#include "cli/commands.hpp"
#include "core/error.hpp"

int main(int argc, char** argv) {
  CLI::App app{
      "COADM: train and evaluate cooperative obstacle-avoidance policies for UAV swarms"};
  app.require_subcommand(1);
  app.set_version_flag("--version", "coadm 0.1.0");
  std::string log_level = "info";
  app.add_option("--log-level", log_level, "trace, debug, info, warn, error, off")
      ->check(CLI::IsMember({"trace", "debug", "info", "warn", "error", "off"}))
      ->capture_default_str();
  app.parse_complete_callback([&] { spdlog::set_level(spdlog::level::from_str(log_level)); });
  coadm::cli::add_sim_command(app);
  coadm::cli::add_describe_obs_command(app);
  coadm::cli::add_check_config_command(app);
  coadm::cli::add_traj_command(app);
  coadm::cli::add_metrics_command(app);
  coadm::cli::add_train_command(app);
  coadm::cli::add_experiment_command(app);
  coadm::cli::add_cloud_command(app);
  coadm::cli::add_edge_command(app);
  coadm::cli::add_launch_command(app);
  coadm::cli::add_fly_command(app);
  coadm::cli::add_view_command(app);
  std::string command_line = "coadm";
  for (int i = 1; i < argc; ++i) command_line += std::string(" ") + argv[i];
  coadm::cli::add_eval_command(app, command_line);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int rc = app.exit(e);
    return rc == 0 ? 0 : 2;
  } catch (const coadm::Interrupted& e) {
    std::fprintf(stderr, "interrupted: %s\n", e.what());
    return 130;
  } catch (const coadm::UserError& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "internal error: %s\n", e.what());
    return 1;
  }
  return 0;
}
