// The evaluation harness: every method x airframe x obstacle count on the
// same seeded scenarios (episode e flies scenario seed `seed + e` for every
// method), in parallel over episodes, with a progress line.
//
// Output directory:
//   episodes.csv    one complete row per episode (appended and flushed as
//                   each finishes, so an interrupted run keeps only complete
//                   rows and resumes where it stopped)
//   aggregate.csv   per method, airframe and obstacle count: episodes,
//                   successes, rates, and mean, 95% CI and n (the episodes
//                   the mean averages; mean and CI "nan" where n = 0) of
//                   every metric (metrics::aggregate says which episodes)
//   report.md       the paper's Table 5 layout (VSSIM per airframe and
//                   method) plus per-obstacle tables of CT, extra distance,
//                   curvature, VSSIM, success and crash rates; n beside every
//                   mean, '-' where it averages no episode
//   *.png           CT, extra distance, curvature, VSSIM against obstacle
//                   count per airframe (the layout of the paper's Fig. 7-10),
//                   points with n = 0 left out
//   trajectories/   .ctraj per episode when save_trajectories is set
#pragma once

#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "metrics/metrics.hpp"

namespace coadm {
class Progress;
}

namespace coadm::eval {

struct EvalSpec {
  std::vector<std::string> methods = {"apfcp", "appatt", "pico", "orca"};
  std::vector<std::string> airframes = {"multirotor", "fixedwing"};
  std::string scenario = "forest";
  std::vector<int> obstacles = {10, 30, 50};
  int episodes = 5;
  uint64_t seed = 1;
  int threads = 2;
  std::string out = "out/eval";
  std::map<std::string, std::string> params;  // method -> parameter YAML
  std::string policy_file;                    // for learned methods without an entry below
  std::map<std::string, std::string> policies;  // "METHOD@AIRFRAME" or "METHOD" -> actor file
  bool save_trajectories = false;
  bool plots = true;
  std::string command_line;  // for the report
  std::string progress_label = "eval";
  Progress* progress = nullptr;  // draw on this line (restarted, left unfinished) instead of a new one
};

// One finished episode: its key and metrics (a row of episodes.csv).
struct EpisodeRow {
  std::string method, airframe;
  int obstacles = 0, episode = 0;
  uint64_t scenario_seed = 0;
  metrics::EpisodeMetrics m;
  double decision_us_per_uav = 0;  // mean wall time of one Policy::act
  double wall_s = 0;               // episode wall time
};

struct EvalSummary {
  int total = 0, ran = 0, resumed = 0;
  std::string report;  // path of report.md
};

// The policy file a learned method flies on an airframe: policies'
// "method@airframe", then "method", then policy_file.
std::string policy_for(const EvalSpec& spec, const std::string& method, const std::string& airframe);

// Validates the spec (methods, airframes, obstacle list, world configs,
// files) before running anything; throws UserError naming what is wrong.
void validate_spec(const EvalSpec& spec);
EvalSummary run_evaluation(const EvalSpec& spec);

// CSV of episode rows: header line and one line per row; the reader drops an
// incomplete last line (no newline) and throws UserError on a foreign header.
std::string episodes_csv_header();
std::string to_csv(const EpisodeRow& r);
std::vector<EpisodeRow> read_episodes_csv(const std::string& path);

// Writes aggregate.csv, report.md and the plots from the episode rows.
void write_reports(const EvalSpec& spec, const std::vector<EpisodeRow>& rows);

}  // namespace coadm::eval
