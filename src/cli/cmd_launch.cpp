// coadm launch: the options of a whole distributed run on this machine; the
// supervisor is edgecloud::launch (src/edgecloud/launch.hpp).
#include <fmt/format.h>

#include <filesystem>
#include <memory>

#include "cli/commands.hpp"
#include "core/error.hpp"
#include "edgecloud/launch.hpp"

namespace coadm::cli {

void add_launch_command(CLI::App& app) {
  auto o = std::make_shared<edgecloud::LaunchPlan>();
  CLI::App* cmd = app.add_subcommand(
      "launch",
      "a distributed run on this machine: a private redis-server, one cloud and K edges, supervised; "
      "the options it does not know go to the cloud (those of coadm train)");
  cmd->allow_extras();
  cmd->add_option("--edges", o->edges, "edge processes")->check(CLI::Range(1, 64))->capture_default_str();
  cmd->add_option("--worlds", o->worlds, "worlds per edge")->check(CLI::Range(1, 4096))->capture_default_str();
  cmd->add_option("--edge-threads", o->threads, "world-stepping threads per edge")
      ->check(CLI::Range(1, 256))
      ->capture_default_str();
  cmd->add_option("--out", o->out, "run directory (the cloud's --out)")->required();
  cmd->add_option("--run", o->run, "run name on the broker (default: the name of --out)");
  cmd->add_option("--redis-server", o->redis, "the redis-server program")->capture_default_str();
  cmd->add_flag("--no-restart", o->no_restart, "do not start a child killed by a signal again");
  cmd->callback([o, cmd] {
    edgecloud::LaunchPlan plan = *o;
    plan.cloud_args = cmd->remaining();
    plan.self = std::filesystem::read_symlink("/proc/self/exe").string();
    edgecloud::launch(plan);
  });
}

}  // namespace coadm::cli
