// The paper's comparison in one command (`coadm experiment paper`): COADM
// and the four learned baselines trained for both airframes with the same
// budget and seed, then all nine methods (the paper's eight plus ORCA-3D)
// evaluated on identical scenario seeds at every obstacle count, then the
// paper's Table 5, gains and Fig. 7-10 beside the measurement.
//
// Stages, each resumable (rerunning the same command continues):
//   1. train   OUT/train/<algo>-<airframe>/ (a `coadm train` run each, its log
//              beside it): each method with its recipe configs/train/<algo>.yaml
//              and --uav <airframe>;
//              preset demo, --minutes M (or --steps N: the same world decisions
//              for every method), --seed S, --obstacles train_obstacles
//   2. evaluate OUT/eval/ (the harness, eval/evaluation.hpp): every method x
//              airframe x obstacle count, `episodes` episodes on scenario seeds
//              eval_seed.. (never the trainers' validation seeds 1000001..);
//              each learned method flies its run's actor_best.pt (chosen on the
//              validation seeds; actor.pt when no evaluation picked one)
//   3. report  OUT/paper.md, table5.csv, gains.csv, training.csv and, with
//              plots, table5.png and gains.png (scripts/plot_paper.py) beside
//              the harness's Fig. 7-10 plots in OUT/eval/
// OUT/experiment.json records the plan; a directory of another plan is refused.
// One progress line covers the experiment, redrawn in place through the
// stages ("paper [1/2 train]": run budget done, rate, ETA; then "paper [2/2
// evaluate]": episodes).
//
// Table 5: VSSIM per method and airframe over all obstacle counts (the
// successful episodes, as the harness averages it), mean and 95% CI, the
// paper's value beside it. Gains as the paper's text computes them,
// (baseline - COADM) / COADM, of VSSIM (similarity) and of the normalized
// curvature cur_nor (Eq. 17, stability).
//
// --quick: the whole pipeline in minutes: configs/scenarios/tiny.yaml (three
// UAVs in the forest) for training and evaluation, 0.2 min per run, one
// episode per obstacle count, no learning-curve plots.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace coadm::eval {

struct PaperPlan {
  double minutes_per_run = 10;   // wall budget of every training run
  int64_t steps_per_run = 0;     // world-decision budget of every run instead (0: the wall budget only)
  int episodes = 5;              // evaluation episodes per method, airframe and obstacle count
  std::vector<int> obstacles = {10, 20, 30, 40, 50};
  int train_obstacles = 20;      // obstacle count of the training worlds
  uint64_t seed = 1;             // training seed of every run
  uint64_t eval_seed = 1;        // scenario seed of evaluation episode 0
  int parallel = 1;              // training runs at a time
  int threads = 2;               // evaluation episodes at a time
  bool quick = false;
  std::string scenario;          // override (default forest; quick: configs/scenarios/tiny.yaml)
  std::string out = "runs/paper";
  bool plots = true;
};

// The methods in the report's order: COADM, the learned baselines, the
// classical ones (the paper's), ORCA-3D.
const std::vector<std::string>& paper_methods();
const std::vector<std::string>& paper_airframes();

// Table 5's VSSIM and the gains of the paper's text (NaN where the paper has none).
double paper_vssim(const std::string& method, const std::string& airframe);
double paper_similarity_gain_pct(const std::string& method, const std::string& airframe);
double paper_stability_gain_pct(const std::string& method, const std::string& airframe);

// Applies --quick's defaults where the plan keeps the normal ones.
void apply_quick(PaperPlan& plan);
// Throws UserError naming what is wrong (sizes, configs missing).
void validate_paper_plan(const PaperPlan& plan);
// The three stages with the coadm binary `exe`.
void run_paper_experiment(const PaperPlan& plan, const std::string& exe, bool progress = true);
// Stage 3 alone (from OUT/eval/episodes.csv and the training runs).
void write_paper_report(const PaperPlan& plan);

}  // namespace coadm::eval
