// coadm eval: every method on identical seeded scenarios, with reports.
#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include "cli/commands.hpp"
#include "core/error.hpp"
#include "eval/evaluation.hpp"
#include "eval/registry.hpp"

namespace coadm::cli {

void add_eval_command(CLI::App& app, const std::string& command_line) {
  auto s = std::make_shared<eval::EvalSpec>();
  auto params = std::make_shared<std::vector<std::string>>();
  auto list = std::make_shared<bool>(false);
  auto no_plots = std::make_shared<bool>(false);
  s->command_line = command_line;
  CLI::App* cmd = app.add_subcommand(
      "eval", "compare methods on identical seeded scenarios: CSV, markdown report, plots");
  cmd->add_option("--method", s->methods, "methods, comma separated (--list-methods)")
      ->delimiter(',')
      ->capture_default_str();
  cmd->add_option("--uav", s->airframes, "airframes: multirotor, fixedwing or YAML files")
      ->delimiter(',')
      ->capture_default_str();
  cmd->add_option("--scenario", s->scenario, "forest, mine, ruins, open or a world YAML")
      ->capture_default_str();
  cmd->add_option("--obstacles", s->obstacles, "obstacle counts, comma separated")
      ->delimiter(',')
      ->capture_default_str();
  cmd->add_option("--episodes", s->episodes, "episodes per method, airframe and obstacle count")
      ->check(CLI::Range(1, 100000))
      ->capture_default_str();
  cmd->add_option("--seed", s->seed, "scenario seed of episode 0 (episode e: seed + e)")
      ->check(seed_check())
      ->capture_default_str();
  cmd->add_option("--out", s->out, "output directory (an existing run there is resumed)")
      ->capture_default_str();
  cmd->add_option("--threads", s->threads, "episodes run in parallel")
      ->check(CLI::Range(1, 256))
      ->capture_default_str();
  cmd->add_option("--params", *params, "planner parameters METHOD=FILE.yaml (repeatable)");
  auto policies = std::make_shared<std::vector<std::string>>();
  cmd->add_option("--policy", *policies,
                  "actor file of the learned methods: FILE (all of them) or METHOD[@AIRFRAME]=FILE "
                  "(repeatable), e.g. --policy qmix@fixedwing=runs/q/actor.pt");
  cmd->add_flag("--save-trajectories", s->save_trajectories, "keep every episode's .ctraj");
  cmd->add_flag("--no-plots", *no_plots, "skip the PNG plots");
  cmd->add_flag("--list-methods", *list, "list the available methods and exit");
  cmd->callback([s, params, policies, list, no_plots] {
    if (*list) {
      for (const auto& n : eval::methods().names()) {
        fmt::print("{:<10} {}\n", n, eval::methods().find(n).description);
      }
      return;
    }
    s->plots = !*no_plots;
    for (const auto& p : *params) {
      const auto eq = p.find('=');
      if (eq == std::string::npos || eq == 0 || eq + 1 == p.size()) {
        throw UserError("--params expects METHOD=FILE, got '" + p + "'");
      }
      s->params[p.substr(0, eq)] = p.substr(eq + 1);
    }
    for (const auto& p : *policies) {
      const auto eq = p.find('=');
      if (eq == std::string::npos) {
        if (!s->policy_file.empty()) throw UserError("--policy: two files for every learned method");
        s->policy_file = p;
      } else if (eq == 0 || eq + 1 == p.size()) {
        throw UserError("--policy expects FILE or METHOD[@AIRFRAME]=FILE, got '" + p + "'");
      } else {
        s->policies[p.substr(0, eq)] = p.substr(eq + 1);
      }
    }
    spdlog::info("eval: {} x {} x obstacles {} x {} episode(s) in {} -> {}",
                 fmt::join(s->methods, ","), fmt::join(s->airframes, ","),
                 fmt::join(s->obstacles, ","), s->episodes, s->scenario, s->out);
    const eval::EvalSummary r = eval::run_evaluation(*s);
    fmt::print("{} episodes ({} run now, {} from an earlier run); report: {}\n", r.total, r.ran,
               r.resumed, r.report);
  });
}

}  // namespace coadm::cli
