// coadm metrics: the evaluation metrics of recorded trajectories.
#include <fmt/format.h>

#include <cmath>

#include "cli/commands.hpp"
#include "core/files.hpp"
#include "metrics/metrics.hpp"

namespace coadm::cli {

namespace {

std::string fmt_num(double v, int prec = 3) {
  return std::isfinite(v) ? fmt::format("{:.{}f}", v, prec) : std::string("-");
}
std::string fmt_ci(const metrics::MeanCi& m, int prec = 3) {
  if (m.n == 0) return "-";
  return fmt::format("{} +- {}", fmt_num(m.mean, prec), fmt_num(m.ci95, prec));
}

}  // namespace

void add_metrics_command(CLI::App& app) {
  struct Opts {
    std::vector<std::string> files;
    std::string json = "metrics.json";
    bool series = false;
  };
  auto o = std::make_shared<Opts>();
  CLI::App* cmd = app.add_subcommand(
      "metrics", "compute CT, extra distance, curvature, VSSIM and more from trajectory files");
  cmd->add_option("files", o->files, "trajectory files (.ctraj)")->required();
  cmd->add_option("--json", o->json, "JSON output (per episode + aggregate)")->capture_default_str();
  cmd->add_flag("--series", o->series, "include the per-frame curvature series in the JSON");
  cmd->callback([o] {
    std::vector<metrics::EpisodeMetrics> eps;
    nlohmann::json per = nlohmann::json::array();
    fmt::print("{:<40} {:>8} {:>8} {:>9} {:>9} {:>8} {:>7} {:>7}\n", "file", "end", "CT [s]",
               "ext [m]", "k [1/m]", "VSSIM", "minsep", "crashed");
    for (const auto& f : o->files) {
      const metrics::EpisodeMetrics m = metrics::compute_episode(sim::read_trajectory(f));
      fmt::print("{:<40} {:>8} {:>8} {:>9} {:>9} {:>8} {:>7} {:>7}\n",
                 f.size() > 40 ? "..." + f.substr(f.size() - 37) : f, m.end,
                 fmt_num(m.completion_time_s, 1), fmt_num(m.extra_distance_m, 1),
                 fmt_num(m.curvature_mean_inv_m, 4), fmt_num(m.vssim, 4),
                 fmt_num(m.min_separation_m, 2), m.uavs_crashed);
      nlohmann::json j = metrics::to_json(m, o->series);
      j["file"] = f;
      per.push_back(j);
      eps.push_back(m);
    }
    // The aggregation of `coadm eval`: flying-quality metrics over the
    // successful episodes only, rates and separation over all.
    const metrics::AggregateMetrics a = metrics::aggregate(eps);
    fmt::print("\n{} episode(s): success {:.0f}% ({}), strict success {:.0f}% ({}), episodes with a crash {:.0f}%\n",
               a.episodes, 100 * a.success_rate, a.successes, 100 * a.strict_success_rate, a.strict_successes,
               100 * a.crash_episode_rate);
    fmt::print("over the {} successful episode(s):\n", a.successes);
    fmt::print("  completion time CT (Eq. 14)  {} s\n", fmt_ci(a.completion_time_s, 2));
    fmt::print("  extra distance (Eq. 15)      {} m swarm, {} m per UAV\n",
               fmt_ci(a.extra_distance_m, 2), fmt_ci(a.extra_distance_per_uav_m, 2));
    fmt::print("  curvature (Eq. 16)           {} 1/m, normalized (Eq. 17) {}\n",
               fmt_ci(a.curvature_mean_inv_m, 4), fmt_ci(a.curvature_normalized_mean, 3));
    fmt::print("  VSSIM (Eq. 18, 1 - SSIM)     {}   SSIM {}\n", fmt_ci(a.vssim, 4),
               fmt_ci(a.ssim, 4));
    fmt::print("  formation RMSE               {} m, largest edge error {}\n",
               fmt_ci(a.formation_rmse_m, 2), fmt_ci(a.max_edge_error, 3));
    fmt::print("over all episodes:\n  min separation               {} m\n", fmt_ci(a.min_separation_m, 2));
    nlohmann::json out = {{"episodes", per}, {"aggregate", metrics::to_json(a)}};
    write_text_atomic(o->json, out.dump(2) + "\n");
    fmt::print("wrote {}\n", o->json);
  });
}

}  // namespace coadm::cli
