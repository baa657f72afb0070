#include "edgecloud/train_logs.hpp"

#include <algorithm>
#include <sstream>
#include <string_view>
#include <vector>

#include "core/files.hpp"
#include "metrics/metrics.hpp"

namespace coadm::edgecloud {

namespace fs = std::filesystem;

namespace {

std::vector<std::string> split_commas(const std::string& line) {
  std::vector<std::string> out;
  size_t b = 0;
  for (size_t e; (e = line.find(',', b)) != std::string::npos; b = e + 1) out.push_back(line.substr(b, e - b));
  out.push_back(line.substr(b));
  return out;
}

}  // namespace

const CsvTable<TrainLogRow>& train_log_table() {
  static const CsvTable<TrainLogRow> t = [] {
    using R = TrainLogRow;
    CsvTable<R> t;
    auto averaged = [&t](const char* key) {
      const auto it = std::find_if(std::begin(kAveraged), std::end(kAveraged),
                                   [key](const AveragedStat& a) { return std::string_view(a.key) == key; });
      const size_t k = static_cast<size_t>(it - std::begin(kAveraged));
      t.number(key, [k](const R& r) { return r.averaged[k]; });
    };
    t.fixed("wall_s", [](const R& r) { return r.wall_s; }, 2)
        .plain("env_steps", [](const R& r) { return r.env_steps; })
        .plain("episodes", [](const R& r) { return r.episodes; })
        .plain("updates", [](const R& r) { return r.updates; })
        .plain("skipped", [](const R& r) { return r.skipped; })
        .number("steps_per_s", [](const R& r) { return r.steps_per_s; })
        .number("updates_per_s", [](const R& r) { return r.updates_per_s; })
        .number("success_rate", [](const R& r) { return r.recent.success; })
        .number("return_mean", [](const R& r) { return r.recent.return_mean; })
        .number("crash_rate", [](const R& r) { return r.recent.crashed; });
    for (const char* k : {"critic_loss", "actor_loss", "alpha_loss", "alpha", "entropy", "q_mean", "td_mean"}) {
      averaged(k);
    }
    t.plain("replay_safe", [](const R& r) { return r.replay_safe; })
        .plain("replay_danger", [](const R& r) { return r.replay_danger; })
        .plain("policy_lag", [](const R& r) { return r.policy_lag; });
    averaged("bc_loss");
    t.number("bc_weight", [](const R& r) { return r.bc_weight; });
    averaged("local_loss");
    averaged("credit_spread");
    t.plain("blowups", [](const R& r) { return r.blowups; })
        .plain("dropped_items", [](const R& r) { return r.dropped_items; })
        .number("predictor_loss", [](const R& r) { return r.predictor_loss; })
        .number("predictor_cv_loss", [](const R& r) { return r.predictor_cv_loss; })
        .plain("predictor_windows", [](const R& r) { return r.predictor_windows; });
    // The size of the credit allocation, the team reward, the curriculum's
    // obstacle count, the training crashes by cause.
    averaged("credit_local");
    averaged("team_reward");
    t.plain("obstacles", [](const R& r) { return r.obstacles; });
    const std::vector<std::string>& causes = sim::crash_cause_names();
    for (size_t c = 0; c < causes.size(); ++c) {
      t.number("crash_" + causes[c], [c](const R& r) { return r.recent.by_cause[c]; });
    }
    return t;
  }();
  return t;
}

const CsvTable<EdgeLogRow>& edges_table() {
  static const CsvTable<EdgeLogRow> t = [] {
    using R = EdgeLogRow;
    CsvTable<R> t;
    t.fixed("wall_s", [](const R& r) { return r.wall_s; }, 2)
        .plain("env_steps", [](const R& r) { return r.env_steps; })
        .plain("edge", [](const R& r) { return r.edge; })
        .plain("edge_env_steps", [](const R& r) { return r.edge_env_steps; })
        .number("steps_per_s", [](const R& r) { return r.steps_per_s; })
        .plain("messages", [](const R& r) { return r.messages; })
        .plain("policy_lag", [](const R& r) { return r.policy_lag; })
        .fixed("staleness_s", [](const R& r) { return r.staleness_s; }, 2)
        .plain("dropped_messages", [](const R& r) { return r.dropped_messages; });
    return t;
  }();
  return t;
}

const CsvTable<EvalLogRow>& eval_table() {
  static const CsvTable<EvalLogRow> t = [] {
    using R = EvalLogRow;
    CsvTable<R> t;
    t.fixed("wall_s", [](const R& r) { return r.wall_s; }, 2)
        .plain("env_steps", [](const R& r) { return r.env_steps; })
        .plain("episodes", [](const R& r) { return r.episodes; })
        .plain("updates", [](const R& r) { return r.updates; })
        .plain("eval_episodes", [](const R& r) { return r.live->episodes; })
        .number("success_rate", [](const R& r) { return r.live->success_rate; })
        .number("uav_done_rate", [](const R& r) { return r.live->uav_done_rate; })
        .number("crash_rate", [](const R& r) { return r.live->crash_rate; })
        .number("return_mean", [](const R& r) { return r.live->return_mean; });
    for (const metrics::MetricField& f : metrics::metric_fields()) {
      if (f.mean) t.number(f.key, [f](const R& r) { return (r.live->metrics.*f.mean).mean; });
    }
    std::vector<std::string> causes = sim::crash_cause_names();
    causes.push_back("timeout");
    for (const std::string& c : causes) {
      t.number("crash_" + c, [c](const R& r) {
        const auto it = r.live->metrics.crash_rate.find(c);
        return it == r.live->metrics.crash_rate.end() ? 0.0 : it->second;
      });
    }
    const double nan = std::nan("");
    t.number("ema_success_rate", [nan](const R& r) { return r.ema ? r.ema->success_rate : nan; })
        .number("ema_uav_done_rate", [nan](const R& r) { return r.ema ? r.ema->uav_done_rate : nan; })
        .number("ema_crash_rate", [nan](const R& r) { return r.ema ? r.ema->crash_rate : nan; })
        .number("ema_return_mean", [nan](const R& r) { return r.ema ? r.ema->return_mean : nan; });
    return t;
  }();
  return t;
}

// Keeps the header and the rows whose env_steps (column 1) is at most limit.
// A log written by another version (a column added since) is carried over
// column by column under today's header, "nan" where it had no such column.
void cut_log(const fs::path& path, const std::string& header, int64_t limit) {
  std::string out = header + "\n";
  if (fs::exists(path)) {
    std::istringstream in(read_file(path));
    std::string line;
    std::getline(in, line);
    const std::vector<std::string> old_cols = split_commas(line), new_cols = split_commas(header);
    std::vector<int> from(new_cols.size(), -1);
    for (size_t k = 0; k < new_cols.size(); ++k) {
      const auto it = std::find(old_cols.begin(), old_cols.end(), new_cols[k]);
      if (it != old_cols.end()) from[k] = static_cast<int>(it - old_cols.begin());
    }
    const bool same = old_cols == new_cols;
    while (std::getline(in, line)) {
      const std::vector<std::string> c = split_commas(line);
      if (c.size() != old_cols.size() || c.size() < 2) continue;  // torn row
      try {
        if (std::stoll(c[1]) > limit) continue;
      } catch (const std::exception&) {
        continue;
      }
      if (same) {
        out += line + "\n";
        continue;
      }
      for (size_t k = 0; k < new_cols.size(); ++k) {
        out += (k ? "," : "") + (from[k] >= 0 ? c[static_cast<size_t>(from[k])] : std::string("nan"));
      }
      out += "\n";
    }
  }
  write_text_atomic(path, out);
}

}  // namespace coadm::edgecloud
