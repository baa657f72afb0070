// The ablation experiment (`coadm experiment ablation`, the paper's Fig. 6):
// full COADM and COADM without each named part, trained on the same seeds and
// the same budget, then compared.
//
// Arms: "full" and, per part p of --ablate (rl::ablation_parts()), "no-p";
// and per lever arm (--arm NAME=CONFIG) "NAME", trained from its own
// training YAML (the base configuration with the lever changed), so a lever
// is measured against its absence on the same seeds and budget.
// Runs: every arm x training seed 1..seeds (seed by seed), each a `coadm train` child
// process (same config, preset, budget and obstacle count; --seed k,
// --ablate p; a lever arm its own config), `parallel` at a time, in OUT/<arm>/seed-<k>/ with its log
// beside it (OUT/<arm>/seed-<k>.log). Resumable: a finished run (OUT/<arm>/
// seed-<k>/done) is kept, an interrupted one resumes from its checkpoint;
// OUT/experiment.json records the plan (the configuration by its content) and a
// directory of another plan is refused. A progress line covers the whole experiment (run budget done,
// rate, ETA).
//
// Results (validation evaluations of each run's eval.csv: the trainer's
// fixed validation seeds, never the evaluation seeds):
//   runs.csv      one row per run: final success, UAVs at goal, return, VSSIM (n), CT, and
//                 wall time and world decisions to the first evaluation with
//                 success >= threshold (empty where never reached)
//   summary.csv   per arm: mean, 95% CI and n over seeds of each of those
//                 (time to threshold over the seeds that reached it, with the
//                 count that did)
//   ablation.md   the table, and the dual pool's effect as the paper states
//                 it (Fig. 6: 25.71% less training time, 64.71% more reward)
//                 beside the measured one
//   curves.png    validation success and return against wall time, mean and
//                 95% band over seeds per arm; fig6.png the paper's two
//                 claims beside the measured values (scripts/plot_ablation.py)
#pragma once

#include <cstdint>
#include <nlohmann/json_fwd.hpp>
#include <string>
#include <vector>

namespace coadm::sim {
struct ScenarioConfig;
}

namespace coadm::eval {

// The world decisions of a scenario that a config file's content does not
// hold (defaults that changed under unchanged files): the flight area's walls
// and how tall the trees are. Part of every experiment's identity and named in
// its report.
nlohmann::json world_decisions(const sim::ScenarioConfig& s);

// A lever arm: its name and the training YAML it trains from.
struct LeverArm {
  std::string name, config;
};
// "NAME=CONFIG" (the --arm option); UserError when it is not of that form.
LeverArm parse_lever_arm(const std::string& text);

struct AblationPlan {
  std::string config;            // training YAML
  std::string preset = "demo";   // paper | demo | smoke
  double minutes = -1;           // wall budget per run (-1: the preset's)
  int64_t steps = 0;             // world-decision budget per run (0: the preset's)
  int obstacles = -1;            // scenario obstacle count override (-1: the scenario's)
  int envs = 0;                  // vectorized worlds override (0: the config's)
  int64_t eval_every = -1;       // world decisions between validation evaluations (-1: the config's)
  int seeds = 3;                 // training seeds 1..seeds
  int parallel = 2;              // runs at a time
  std::vector<std::string> parts;  // ablated parts (default: rl::paper_parts())
  std::vector<LeverArm> levers;    // lever arms beside full and the ablations
  double threshold = 0.8;        // validation success that counts as "trained"
  std::string out = "runs/ablation";
  bool plots = true;
};

struct AblationRun {
  std::string arm;        // "full" or "no-<part>"
  std::string ablated;    // the part ("" for full and lever arms)
  std::string config;     // the training YAML the run trains from
  int seed = 1;
  std::string dir;
};

// Checks the plan (config readable, parts known, sizes positive); throws
// UserError naming what is wrong.
void validate_plan(const AblationPlan& plan);
std::vector<AblationRun> plan_runs(const AblationPlan& plan);

// Trains every run not finished yet with the coadm binary `exe`, then writes
// the results. Throws UserError when a run fails (its log named).
void run_ablation_experiment(const AblationPlan& plan, const std::string& exe, bool progress = true);

// One run's outcome, from its eval.csv.
struct RunOutcome {
  int evaluations = 0;
  double final_success = 0, final_return = 0;
  double final_uav_done = 0;               // share of the UAVs at their goals in the last evaluation
  double best_success = 0;                 // the best validation success of the run
  double final_vssim = 0, final_ct_s = 0;  // NaN without a successful episode
  int final_successes = 0;                 // n of those
  double time_to_threshold_s = -1;         // -1: never reached
  int64_t decisions_to_threshold = -1;
  double wall_s = 0;
  int64_t env_steps = 0;  // world decisions at the last evaluation
  int64_t updates = 0;    // learner updates at the last evaluation
};
RunOutcome read_run_outcome(const std::string& eval_csv, double threshold);

// runs.csv, summary.csv, ablation.md (and the plots) from finished runs.
void write_ablation_results(const AblationPlan& plan);

}  // namespace coadm::eval
