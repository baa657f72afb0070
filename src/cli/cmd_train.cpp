// coadm train: the COADM learner on vectorized worlds, one process (the
// collector on its own thread, in-process transport).
#include <fmt/format.h>
#include <fmt/ranges.h>

#include <atomic>
#include <csignal>
#include <cstdio>
#include <filesystem>

#include "cli/commands.hpp"
#include "cli/train_options.hpp"
#include "core/error.hpp"
#include "core/process.hpp"
#include "eval/registry.hpp"
#include "edgecloud/trainer.hpp"
#include "rl/train_config.hpp"

namespace coadm::cli {

std::string train_config_path(const TrainOptions& o) {
  return o.config.empty() ? rl::default_train_config(o.algo.empty() ? "coadm" : o.algo) : o.config;
}

void add_train_options(CLI::App* cmd, const std::shared_ptr<TrainOptions>& o) {
  cmd->add_option("--config", o->config,
                  "training YAML, one recipe for both airframes (default: configs/train/<algo>.yaml)")
      ->check(CLI::ExistingFile);
  cmd->add_option("--algo", o->algo,
                  fmt::format("algorithm: {} (default: the config's algo key)", fmt::join(rl::algorithms(), ", ")))
      ->check(CLI::IsMember(rl::algorithms()));
  cmd->add_option("--uav", o->uav, "airframe: multirotor or fixedwing (default: the config's); picks the config's per_airframe block")
      ->check(CLI::IsMember({"multirotor", "fixedwing"}));
  cmd->add_option("--scenario", o->scenario,
                  "scenario name or YAML, overriding the config's (agent_num follows its swarm size)");
  cmd->add_option("--preset", o->preset, "budget: paper (Table 4), demo (minutes), smoke (seconds)")
      ->check(CLI::IsMember({"paper", "demo", "smoke"}))
      ->capture_default_str();
  cmd->add_option("--out", o->out, "run directory (default runs/<config>-<preset>)");
  cmd->add_flag("--resume", o->resume, "continue the run in --out from its checkpoint");
  cmd->add_option("--device", o->device, "cpu, cuda or auto (default: the config's)")
      ->check(CLI::IsMember({"cpu", "cuda", "auto"}));
  cmd->add_option("--minutes", o->minutes, "wall-clock budget in minutes (0: none)")
      ->check(CLI::Range(0.0, 1e6));
  cmd->add_option("--steps", o->steps, "world-decision budget (overrides the preset's stepsize)")
      ->check(CLI::Range(int64_t{1}, int64_t{1} << 50));
  cmd->add_option("--pool", o->pool,
                  "capacity of each experience pool in world decisions (overrides safety_buffer and "
                  "danger_buffer, and the smoke preset's)")
      ->check(CLI::Range(1, 100000000));
  cmd->add_option("--obstacles", o->obstacles, "override the scenario's obstacle count")
      ->check(CLI::Range(0, 10000));
  cmd->add_option("--envs", o->envs, "vectorized worlds (overrides num_envs)")->check(CLI::Range(1, 4096));
  cmd->add_option("--seed", o->seed, "seed (overrides the config's)")->check(seed_check())->each([o](const std::string&) {
    o->seed_set = true;
  });
  cmd->add_option("--eval-every", o->eval_every,
                  "world decisions between validation evaluations (overrides eval_every; 0: only at the end)")
      ->check(CLI::Range(int64_t{0}, int64_t{1} << 50));
  cmd->add_option("--ablate", o->ablate,
                  fmt::format("parts of COADM to turn off, comma separated: {} (the ablations)",
                              fmt::join(rl::ablation_parts(), ", ")))
      ->delimiter(',');
  cmd->add_flag("--save-replay", o->save_replay,
                "keep the experience pool in the checkpoint (save_replay: large), so a run that spans "
                "sittings resumes with it");
  cmd->add_flag("--no-plots", o->no_plots, "skip learning_curves.png");
  cmd->add_flag("--quiet", o->quiet, "no progress line");
}

edgecloud::TrainRun make_train_run(const TrainOptions& o, const std::string& command, const std::string& default_out) {
  const rl::Preset preset = rl::preset_from_string(o.preset);
  const std::string config = train_config_path(o);
  edgecloud::TrainRun run;
  run.cfg = rl::load_train_config(config, preset, o.uav);
  if (!o.algo.empty() && o.algo != run.cfg.algo) {
    throw UserError(fmt::format("--algo {}: {} trains {} (its algo key); pass a config of {} or leave out --algo",
                                o.algo, config, run.cfg.algo, o.algo));
  }
  if (!o.scenario.empty()) run.cfg.scenario = o.scenario;
  if (!o.device.empty()) run.cfg.device = o.device;
  if (o.minutes >= 0) run.cfg.max_minutes = o.minutes;
  if (o.steps > 0) run.cfg.stepsize = o.steps;
  if (o.envs > 0) run.cfg.num_envs = o.envs;
  if (o.pool > 0) {
    run.cfg.safety_buffer = o.pool;
    if (run.cfg.danger_buffer > 0) run.cfg.danger_buffer = o.pool;
  }
  if (o.eval_every >= 0) run.cfg.eval_every = o.eval_every;
  if (o.seed_set) run.cfg.seed = o.seed;
  if (o.save_replay) run.cfg.save_replay = true;
  rl::apply_ablation(run.cfg, o.ablate);
  run.world = sim::resolve_world_config(run.cfg.airframe, run.cfg.scenario, o.obstacles);
  if (!o.scenario.empty()) run.cfg.agent_num = run.world.episode.n_uav;
  run.out_dir = !o.out.empty()           ? o.out
                : !default_out.empty() ? default_out
                                       : "runs/" + std::filesystem::path(config).stem().string() +
                                             (o.uav.empty() ? "" : "-" + o.uav) + "-" + o.preset;
  run.resume = o.resume;
  run.plots = !o.no_plots;
  run.progress = !o.quiet;
  run.description = fmt::format("{} --config {} --preset {}", command, config, o.preset);
  if (!o.uav.empty()) run.description += " --uav " + o.uav;
  if (!o.scenario.empty()) run.description += " --scenario " + o.scenario;
  if (!o.ablate.empty()) run.description += fmt::format(" --ablate {}", fmt::join(o.ablate, ","));
  if (run.cfg.expert != "none") {
    // The expert planner comes from the evaluation registry (built-in
    // parameters, configs/planners/*.yaml document them); one per world.
    const eval::MethodRegistry& registry = eval::methods();
    registry.find(run.cfg.expert);
    eval::MethodArgs args;
    args.airframe = run.world.airframe.type;
    run.make_expert = [&registry, name = run.cfg.expert, args] { return registry.make(name, args); };
  }
  return run;
}

void add_train_command(CLI::App& app) {
  auto o = std::make_shared<TrainOptions>();
  CLI::App* cmd = app.add_subcommand(
      "train",
      "train COADM (multi-agent SAC, QMIX critic, dual replay) or a learned baseline (--algo); logs, "
      "checkpoints, actor.pt");
  add_train_options(cmd, o);
  cmd->callback([o] {
    const std::string config = train_config_path(*o);
    edgecloud::TrainRun run = make_train_run(*o, "coadm train");
    fmt::print("train: {} from {} on the {}, {} -> {}\n", run.cfg.algo, config,
               sim::to_string(run.world.airframe.type), run.world.source, run.out_dir);
    std::fflush(stdout);
    // Ctrl-C or SIGTERM: the run stops at its next step with its checkpoint
    // and actor written (exit 130); a second one ends it at once.
    edgecloud::TrainSummary s;
    {
      const StopSignals stop;
      s = edgecloud::train(run, stop.flag());
    }
    fmt::print("trained {} world decisions, {} episodes, {} updates ({} skipped) in {:.0f} s\n",
               s.env_steps, s.episodes, s.updates, s.skipped, s.wall_s);
    if (!s.evals.empty()) {
      const edgecloud::EvalResult& e = s.evals.back();
      fmt::print("final evaluation ({} validation episodes): success {:.0f}%, UAVs at goal {:.0f}%, "
                 "crashed {:.0f}%, return {:.1f}\n",
                 e.episodes, 100 * e.success_rate, 100 * e.uav_done_rate, 100 * e.crash_rate, e.return_mean);
    }
    if (!s.ema_evals.empty()) {
      const edgecloud::EvalResult& e = s.ema_evals.back();
      fmt::print("weight-averaged actor on the same episodes: success {:.0f}%, UAVs at goal {:.0f}%, "
                 "crashed {:.0f}%, return {:.1f} ({})\n",
                 100 * e.success_rate, 100 * e.uav_done_rate, 100 * e.crash_rate, e.return_mean, s.ema_actor_path);
    }
    fmt::print("actor: {}\ncheckpoint: {}\nlogs: {}/train_log.csv, {}/eval.csv\n", s.actor_path,
               s.checkpoint_path, run.out_dir, run.out_dir);
    if (s.interrupted) {
      std::fflush(stdout);
      throw Interrupted(fmt::format("the run stopped at {} world decisions before its budget; continue it with "
                                    "the same command and --resume",
                                    s.env_steps));
    }
  });
}

}  // namespace coadm::cli
