// The training job's three logs (trainer.hpp says what their columns mean):
// a row struct and one column table each, and the cut of a log back to its
// checkpoint on resume. Internal to the training job.
#pragma once

#include <array>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <iterator>
#include <string>

#include "core/csv_table.hpp"
#include "edgecloud/trainer.hpp"
#include "rl/learn/learner.hpp"
#include "sim/world.hpp"

namespace coadm::edgecloud {

using rl::UpdateStats;

// Success, return, crashed share and crashed shares by cause of the recent
// training episodes (their means: NaN before the first one ends).
struct RecentEpisodes {
  double success = 0, return_mean = 0, crashed = 0;
  std::array<double, sim::kNumCrashCauses - 1> by_cause{};  // crash_cause_names() order
};

// The learner's statistics train_log.csv averages over a log interval's updates.
struct AveragedStat {
  const char* key;
  double UpdateStats::*value;
};
constexpr AveragedStat kAveraged[] = {
    {"critic_loss", &UpdateStats::critic_loss}, {"actor_loss", &UpdateStats::actor_loss},
    {"alpha_loss", &UpdateStats::alpha_loss},   {"alpha", &UpdateStats::alpha_mean},
    {"entropy", &UpdateStats::entropy},         {"q_mean", &UpdateStats::q_mean},
    {"td_mean", &UpdateStats::td_mean},         {"bc_loss", &UpdateStats::bc_loss},
    {"local_loss", &UpdateStats::local_loss},   {"credit_spread", &UpdateStats::credit_spread},
    {"credit_local", &UpdateStats::credit_local}, {"team_reward", &UpdateStats::team_reward}};
constexpr size_t kNumAveraged = std::size(kAveraged);

// Sums of the averaged statistics since the last log row.
struct UpdateSums {
  std::array<double, kNumAveraged> sum{};
  int n = 0;
  void add(const UpdateStats& u) {
    for (size_t k = 0; k < kNumAveraged; ++k) sum[k] += u.*kAveraged[k].value;
    ++n;
  }
  std::array<double, kNumAveraged> means() const {
    std::array<double, kNumAveraged> m{};
    for (size_t k = 0; k < kNumAveraged; ++k) m[k] = n ? sum[k] / n : std::nan("");
    return m;
  }
};

// train_log.csv: one row per log interval.
struct TrainLogRow {
  double wall_s = 0, steps_per_s = 0, updates_per_s = 0, bc_weight = 0;
  int64_t env_steps = 0, episodes = 0, blowups = 0, dropped_items = 0, predictor_windows = 0;
  uint64_t updates = 0, skipped = 0, policy_lag = 0;
  size_t replay_safe = 0, replay_danger = 0;
  int obstacles = 0;
  RecentEpisodes recent;
  std::array<double, kNumAveraged> averaged{};  // NaN: no update in the interval
  double predictor_loss = 0, predictor_cv_loss = 0;
};

// edges.csv: one row per collecting edge and log interval.
struct EdgeLogRow {
  double wall_s = 0, steps_per_s = 0, staleness_s = 0;
  int64_t env_steps = 0, edge_env_steps = 0, messages = 0, dropped_messages = 0;
  uint64_t policy_lag = 0;
  std::string edge;
};

// eval.csv: one row per evaluation on the validation seeds: its counters,
// every aggregated metric (metrics::metric_fields(): the harness's names),
// the crashed UAVs by cause and those still flying at the time limit over
// all UAVs, and the weight-averaged actor on the same episodes (NaN when off).
struct EvalLogRow {
  double wall_s = 0;
  int64_t env_steps = 0, episodes = 0;
  uint64_t updates = 0;
  const EvalResult* live = nullptr;
  const EvalResult* ema = nullptr;
};

const CsvTable<TrainLogRow>& train_log_table();

const CsvTable<EdgeLogRow>& edges_table();

const CsvTable<EvalLogRow>& eval_table();

// Keeps the header and the rows whose env_steps (column 1) is at most limit.
// A log written by another version (a column added since) is carried over
// column by column under today's header, "nan" where it had no such column.
void cut_log(const std::filesystem::path& path, const std::string& header, int64_t limit);

}  // namespace coadm::edgecloud
