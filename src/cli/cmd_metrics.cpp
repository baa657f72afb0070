// coadm metrics: the evaluation metrics of recorded trajectories.
#include <fmt/format.h>

#include <cmath>

#include "cli/commands.hpp"
#include "core/files.hpp"
#include "core/format.hpp"
#include "metrics/metrics.hpp"

namespace coadm::cli {

namespace {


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
                 fixed_number(m.completion_time_s, 1), fixed_number(m.extra_distance_m, 1),
                 fixed_number(m.curvature_mean_inv_m, 4), fixed_number(m.vssim, 4),
                 fixed_number(m.min_separation_m, 2), m.uavs_crashed);
      nlohmann::json j = metrics::to_json(m, o->series);
      j["file"] = f;
      per.push_back(j);
      eps.push_back(m);
    }
    // The aggregation of `coadm eval`: flying-quality metrics over the
    // successful episodes only, rates and separation over all.
    const metrics::AggregateMetrics a = metrics::aggregate(eps);
    fmt::print("\n{}", metrics::summary_text(a));
    nlohmann::json out = {{"episodes", per}, {"aggregate", metrics::to_json(a)}};
    write_text_atomic(o->json, out.dump(2) + "\n");
    fmt::print("wrote {}\n", o->json);
  });
}

}  // namespace coadm::cli
