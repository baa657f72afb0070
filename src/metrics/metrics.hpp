// Evaluation metrics computed from recorded trajectories (sim/trajectory.hpp),
// usable on their own (`coadm metrics FILE...`). Equation numbers are the
// paper's; where its extraction is garbled the reading below is the one
// implemented.
//
// Per episode:
//  - completion time (Eq. 14, inner term): max over UAVs of the time each
//    reached its goal slot; defined only for successful episodes.
//  - extra flight distance (Eq. 15): sum over UAVs of (flown path length -
//    straight-line distance from its start to where its path ends), path
//    length from the recorded frames while the UAV was flying; also per-UAV
//    mean. Path and straight line share both end points, so a straight
//    flight gives 0 and no flight gives less (a UAV stops within the goal
//    radius of its slot, not at the slot's centre: a line to the centre made
//    a direct flight look shorter than straight).
//  - trajectory curvature (Eq. 16): Menger curvature of each three
//    consecutive points of a flying UAV's path,
//        k = 2 |(p1 - p0) x (p2 - p0)| / (|p1 - p0| |p2 - p1| |p2 - p0|)
//          = 2 sin(theta) / chord   [1/m],
//    over the recorded points thinned so that kept points are at least
//    ds = 0.5 v_max record_dt apart (from the header; every point when it
//    lacks them), so hovering jitter adds no points; swarm curvature per
//    time point = mean over UAVs of the points kept at that frame;
//    Eq. 17 normalizes that series by its min and max to
//    [-1, 1]: k_n = 2 (k - min) / (max - min) - 1 (0 when max = min). Also
//    the mean curvature over all points in 1/m, comparable across runs.
//  - formation similarity (Eq. 18): at every frame where all UAVs fly, SSIM
//    of the vector x of the n(n-1)/2 pairwise distances against the vector y
//    of the reference formation's:
//        SSIM = (2 mx my + C1)(2 sxy + C2) / ((mx^2 + my^2 + C1)(sx^2 + sy^2 + C2))
//    C1 = (0.01 L)^2, C2 = (0.03 L)^2, L = max(y) - min(y); averaged over
//    those frames. Reported as VSSIM = 1 - SSIM ("closer to 0 is better",
//    Table 5) with SSIM beside it.
//  - largest edge error: the largest relative error |d_ij - d*_ij| / d*_ij of
//    the same pairwise distances against the reference formation's, over the
//    frames where every UAV flies after the first kStrictSettleS seconds
//    (the start); strict success (after RSC, arXiv 2606.04248) is success
//    with no collision and that error under kStrictEdgeError all along.
//  - success (all UAVs at their goal), crashes by cause (incl. timeout),
//    minimum separation between flying UAVs, formation RMSE to the slots
//    (slot = swarm centre estimate mean(p_j - d_j) + d_i) over all-flying frames.
// Aggregates over episodes (aggregate(), the one aggregation of `coadm eval`,
// `coadm metrics` and the trainer): rates, crashes and minimum separation
// over all episodes; every metric of flying the task well (CT, extra
// distance, curvature, similarity, RMSE, edge error: fields with
// successful_only) over the successful episodes only, since a swarm that
// crashes early would otherwise look the most similar and smoothest, and a
// crashed UAV has no completion time. Every mean comes with a 95% confidence
// interval (Student t). paired() compares two methods on the scenarios both
// complete.
#pragma once

#include <cstdint>
#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <utility>
#include <vector>

#include "sim/trajectory.hpp"

namespace coadm::metrics {

struct EpisodeMetrics {
  std::string end;  // success | crash | timeout | stopped
  bool success = false;
  int n_uav = 0, uavs_done = 0, uavs_crashed = 0, uavs_timed_out = 0;
  std::map<std::string, int> crashes;  // cause -> UAVs (obstacle, uav, ground, altitude, numerical)
  double duration_s = 0;
  double completion_time_s = 0;        // Eq. 14 (NaN unless success)
  double extra_distance_m = 0;         // Eq. 15, swarm sum
  double extra_distance_per_uav_m = 0;
  double path_length_m = 0;            // swarm sum
  double curvature_mean_inv_m = 0;     // mean Menger curvature [1/m]
  double curvature_normalized_mean = 0;  // mean of the Eq. 17 series
  std::vector<double> swarm_curvature;   // per frame [1/m] (NaN where undefined)
  std::vector<double> swarm_curvature_normalized;  // Eq. 17
  double ssim = 0, vssim = 0;          // Eq. 18 (NaN if no all-flying frame)
  int formation_frames = 0;            // frames used for SSIM / RMSE
  double min_separation_m = 0;         // between flying UAVs (inf if < 2 fly)
  double formation_rmse_m = 0;
  double max_edge_error = 0;           // largest relative edge-length error after the start (NaN if none)
};

// Strict success: every UAV at its goal, no collision, and the formation's
// edge lengths within kStrictEdgeError of the reference's over the flight
// after its first kStrictSettleS seconds.
constexpr double kStrictEdgeError = 0.10;
constexpr double kStrictSettleS = 2.0;
bool strict_success(const EpisodeMetrics& m);

EpisodeMetrics compute_episode(const sim::Trajectory& t);

// Mean with a 95% confidence half-width (Student t; 0 for n < 2).
struct MeanCi {
  double mean = 0, ci95 = 0;
  int n = 0;
};
MeanCi mean_ci(const std::vector<double>& values);  // NaNs are skipped

struct AggregateMetrics {
  int episodes = 0, successes = 0, strict_successes = 0;
  double success_rate = 0, strict_success_rate = 0;
  double crash_episode_rate = 0;            // episodes with at least one crash
  std::map<std::string, double> crash_rate; // cause -> crashed UAVs / all UAVs
  MeanCi completion_time_s, extra_distance_m, extra_distance_per_uav_m;  // successful episodes
  MeanCi curvature_mean_inv_m, curvature_normalized_mean, vssim, ssim, formation_rmse_m;
  MeanCi max_edge_error;
  MeanCi min_separation_m;
};
AggregateMetrics aggregate(const std::vector<EpisodeMetrics>& episodes);

// A paired comparison of two methods on the same scenarios: one metric's
// values keyed by scenario (obstacle count, scenario seed), each method's
// successful episodes only; the pairs are the keys both hold with finite
// values. Means of each over the pairs and the mean difference a - b with
// its 95% confidence half-width (Student t over the pairs).
using ScenarioKey = std::pair<int, uint64_t>;
struct Paired {
  int pairs = 0;
  double mean_a = 0, mean_b = 0;
  MeanCi diff;
};
Paired paired(const std::map<ScenarioKey, double>& a, const std::map<ScenarioKey, double>& b);

// The scalar metrics, one row each. Everything that lists metrics iterates
// this table: aggregate(), the JSON of episodes and aggregates, the
// harness's episodes.csv (write and read), aggregate.csv, report tables and
// plots, the trainer's eval.csv. A new metric is its field in EpisodeMetrics
// (and, when aggregated, AggregateMetrics) plus one row here.
struct MetricField {
  const char* key;                          // CSV column and JSON key
  double EpisodeMetrics::*value;
  MeanCi AggregateMetrics::*mean;           // nullptr: not aggregated
  bool successful_only;                     // aggregate() averages successful episodes only
  const char* title;                        // report tables (nullptr: none)
  const char* unit;
  int precision;
};
const std::vector<MetricField>& metric_fields();

// "mean +- ci95" with `precision` decimals; "-" when it averages no episode.
std::string to_text(const MeanCi& m, int precision);
// The aggregate for a console (`coadm metrics`, `coadm fly`): the rates,
// then every aggregated metric of metric_fields() with its title, unit and
// the episodes it averages, successful-only ones first. One line each.
std::string summary_text(const AggregateMetrics& a);

nlohmann::json to_json(const EpisodeMetrics& m, bool with_series = false);
nlohmann::json to_json(const MeanCi& m);
nlohmann::json to_json(const AggregateMetrics& a);

// Pairwise distances |p_i - p_j|, i < j, in row order (n(n-1)/2 values).
void pairwise_distances(const std::vector<Eigen::Vector3d>& p, std::vector<double>& out);
// SSIM of two equal-length vectors with C1, C2 from the range L of y.
double ssim(const std::vector<double>& x, const std::vector<double>& y);
// Menger curvature of three points (NaN if two are closer than 1 mm).
double menger_curvature(const Eigen::Vector3d& p0, const Eigen::Vector3d& p1,
                        const Eigen::Vector3d& p2);

}  // namespace coadm::metrics
