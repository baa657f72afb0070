// coadm experiment ablation: full COADM and each ablation on the same seeds
// and budget (eval/experiment.hpp), resumable, one progress line.
// coadm experiment paper: COADM and the learned baselines trained for both
// airframes, all nine methods evaluated, Table 5 and Fig. 7-10 (eval/paper.hpp).
#include <fmt/format.h>
#include <unistd.h>

#include <filesystem>

#include "cli/commands.hpp"
#include "core/error.hpp"
#include "eval/experiment.hpp"
#include "eval/paper.hpp"
#include "rl/train_config.hpp"

namespace coadm::cli {

namespace {
// This binary, to start the training runs with.
std::string self_path() {
  std::error_code ec;
  const auto p = std::filesystem::read_symlink("/proc/self/exe", ec);
  if (ec) throw UserError("cannot find the coadm binary (/proc/self/exe): " + ec.message());
  return p.string();
}
}  // namespace

namespace {

void add_paper_command(CLI::App& exp) {
  auto p = std::make_shared<eval::PaperPlan>();
  auto quiet = std::make_shared<bool>(false);
  CLI::App* cmd = exp.add_subcommand(
      "paper", "train COADM and the learned baselines (QMIX, MA2D3QN, MATD3, MADDPG) for both airframes, "
               "evaluate all nine methods at 10-50 obstacles; Table 5, gains and Fig. 7-10 beside the paper's");
  auto* minutes = cmd->add_option("--minutes-per-run", p->minutes_per_run,
                                  "wall-clock budget of every training run (10 runs)")
                      ->check(CLI::Range(0.001, 1e6))
                      ->capture_default_str();
  cmd->add_option("--steps-per-run", p->steps_per_run,
                  "world-decision budget of every run (the same steps for every method; the wall budget "
                  "still caps it)")
      ->check(CLI::Range(int64_t{1}, int64_t{1} << 50));
  auto* episodes = cmd->add_option("--episodes", p->episodes,
                                   "evaluation episodes per method, airframe and obstacle count")
                       ->check(CLI::Range(1, 100000))
                       ->capture_default_str();
  cmd->add_option("--obstacles", p->obstacles, "obstacle counts of the evaluation (comma separated)")
      ->delimiter(',')
      ->capture_default_str();
  cmd->add_option("--train-obstacles", p->train_obstacles, "obstacle count of the training worlds")
      ->check(CLI::Range(0, 10000))
      ->capture_default_str();
  cmd->add_option("--seed", p->seed, "training seed of every run")->check(seed_check())->capture_default_str();
  cmd->add_option("--eval-seed", p->eval_seed, "scenario seed of evaluation episode 0")
      ->check(seed_check())
      ->capture_default_str();
  cmd->add_option("--parallel", p->parallel, "training runs at a time")->check(CLI::Range(1, 64))->capture_default_str();
  cmd->add_option("--threads", p->threads, "evaluation episodes at a time")->check(CLI::Range(1, 256))->capture_default_str();
  cmd->add_option("--scenario", p->scenario, "scenario YAML of training and evaluation (default forest)")
      ->check(CLI::ExistingFile);
  cmd->add_flag("--quick", p->quick,
                "the whole pipeline in minutes: configs/scenarios/tiny.yaml, 0.2 min per run, 1 episode "
                "(unless given)");
  cmd->add_option("--out", p->out, "experiment directory (an existing one is resumed)")->capture_default_str();
  cmd->add_flag("--no-plots", [p](int64_t) { p->plots = false; }, "skip every plot");
  cmd->add_flag("--quiet", *quiet, "no progress line");
  cmd->callback([p, quiet, minutes, episodes] {
    if (p->quick) {
      if (minutes->count() == 0) p->minutes_per_run = 0.2;
      if (episodes->count() == 0) p->episodes = 1;
      eval::apply_quick(*p);
    }
    eval::run_paper_experiment(*p, self_path(), !*quiet);
    fmt::print("paper: {}/paper.md (table5.csv, gains.csv, training.csv, eval/){}\n", p->out,
               p->plots ? "; plots table5.png, gains.png, eval/*.png" : "");
  });
}

}  // namespace

void add_experiment_command(CLI::App& app) {
  CLI::App* exp = app.add_subcommand("experiment", "experiments over many training runs");
  exp->require_subcommand(1);
  auto p = std::make_shared<eval::AblationPlan>();
  p->parts = rl::paper_parts();
  auto quiet = std::make_shared<bool>(false);
  CLI::App* cmd = exp->add_subcommand(
      "ablation", "train full COADM, COADM without each part and lever arms on the same seeds and budget; "
                  "table, curves and the paper's Fig. 6 beside the measured effect");
  cmd->add_option("--config", p->config,
                  "training YAML of the full arm (e.g. configs/train/coadm.yaml; its airframe: picks the airframe)")
      ->required()
      ->check(CLI::ExistingFile);
  cmd->add_option("--preset", p->preset, "budget preset of every run: paper, demo, smoke")
      ->check(CLI::IsMember({"paper", "demo", "smoke"}))
      ->capture_default_str();
  cmd->add_option("--minutes", p->minutes, "wall-clock budget per run (default: the preset's)")
      ->check(CLI::Range(0.0, 1e6));
  cmd->add_option("--steps", p->steps, "world-decision budget per run (default: the preset's)")
      ->check(CLI::Range(int64_t{1}, int64_t{1} << 50));
  cmd->add_option("--seeds", p->seeds, "training seeds 1..N per arm")->check(CLI::Range(1, 1000))
      ->capture_default_str();
  cmd->add_option("--ablate", p->parts,
                  fmt::format("parts to ablate, one arm each, comma separated: the paper's {} (default) or the "
                              "recipe's levers {}; none: no ablation arm",
                              fmt::join(rl::paper_parts(), ", "), fmt::join(rl::lever_parts(), ", ")))
      ->delimiter(',')
      ->capture_default_str();
  auto arms = std::make_shared<std::vector<std::string>>();
  cmd->add_option("--arm", *arms,
                  "a lever arm NAME=CONFIG: trained from its own YAML (the base config with one lever "
                  "changed) on the same seeds and budget; repeatable");
  cmd->add_option("--obstacles", p->obstacles, "override the scenario's obstacle count")
      ->check(CLI::Range(0, 10000));
  cmd->add_option("--envs", p->envs, "vectorized worlds per run (overrides num_envs)")
      ->check(CLI::Range(1, 4096));
  cmd->add_option("--eval-every", p->eval_every,
                  "world decisions between validation evaluations of every run (the curves' resolution; "
                  "overrides eval_every)")
      ->check(CLI::Range(int64_t{0}, int64_t{1} << 50));
  cmd->add_option("--parallel", p->parallel, "runs at a time (2 on a 2-core machine: one core each)")
      ->check(CLI::Range(1, 256))
      ->capture_default_str();
  cmd->add_option("--threshold", p->threshold, "validation success that counts as trained")
      ->check(CLI::Range(0.01, 1.0))
      ->capture_default_str();
  cmd->add_option("--out", p->out, "experiment directory (an existing one is resumed)")
      ->capture_default_str();
  cmd->add_flag("--no-plots", [p](int64_t) { p->plots = false; }, "skip curves.png and fig6.png");
  cmd->add_flag("--quiet", *quiet, "no progress line");
  add_paper_command(*exp);
  cmd->callback([p, quiet, arms] {
    if (p->parts.size() == 1 && p->parts[0] == "none") p->parts.clear();
    for (const std::string& a : *arms) p->levers.push_back(eval::parse_lever_arm(a));
    eval::run_ablation_experiment(*p, self_path(), !*quiet);
    fmt::print("ablation: {}/ablation.md (runs.csv, summary.csv, fig6.csv{})\n", p->out,
               p->plots ? ", curves.png, fig6.png" : "");
  });
}

}  // namespace coadm::cli
