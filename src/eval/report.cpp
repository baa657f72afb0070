// aggregate.csv, report.md and the plots of an evaluation.
#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <ctime>
#include <filesystem>
#include <map>
#include <tuple>
#include <vector>

#include "core/csv_table.hpp"
#include "core/files.hpp"
#include "core/process.hpp"
#include "eval/evaluation.hpp"
#include "sim/world.hpp"

namespace coadm::eval {

namespace fs = std::filesystem;

namespace {

struct Group {
  std::vector<metrics::EpisodeMetrics> eps;
  std::vector<double> decision_us;
};

// "mean ± ci95 (n=k)", "mean (n=1)", or "-" where the mean averages no
// episode (never a number from other episodes, never "nan").
std::string cell(const metrics::MeanCi& m, int prec) {
  if (m.n == 0 || !std::isfinite(m.mean)) return "-";
  if (m.n == 1) return fmt::format("{:.{}f} (n=1)", m.mean, prec);
  return fmt::format("{:.{}f} ± {:.{}f} (n={})", m.mean, prec, m.ci95, prec, m.n);
}
// A rate with the episodes behind it: "40% (2/5)".
std::string rate_cell(double rate, int episodes) {
  return fmt::format("{:.0f}% ({}/{})", 100 * rate, static_cast<int>(std::lround(rate * episodes)),
                     episodes);
}

// The aggregated metrics of the report and plots (metrics::metric_fields()).
std::vector<metrics::MetricField> report_metrics() {
  std::vector<metrics::MetricField> r;
  for (const metrics::MetricField& f : metrics::metric_fields()) {
    if (f.mean && f.title) r.push_back(f);
  }
  return r;
}

// The metrics the paired comparisons set side by side.
struct PairedMetric {
  const char* key;
  double metrics::EpisodeMetrics::*value;
  const char* title;
  int precision;
};
const PairedMetric kPairedMetrics[] = {
    {"vssim", &metrics::EpisodeMetrics::vssim, "VSSIM", 3},
    {"completion_time_s", &metrics::EpisodeMetrics::completion_time_s, "CT [s]", 1},
    {"extra_distance_per_uav_m", &metrics::EpisodeMetrics::extra_distance_per_uav_m, "extra distance per UAV [m]", 1},
    {"curvature_mean_inv_m", &metrics::EpisodeMetrics::curvature_mean_inv_m, "curvature [1/m]", 4},
};
constexpr int kPairsForAgreement = 10;
// The crash causes of aggregate.csv, then the UAVs still flying at the time limit.
// aggregate.csv: one row per method, airframe and obstacle count.
struct AggregateRow {
  std::string method, airframe;
  int obstacles = 0;
  metrics::AggregateMetrics ag;
  metrics::MeanCi decision_us;
};
const CsvTable<AggregateRow>& aggregate_table() {
  static const CsvTable<AggregateRow> t = [] {
    using R = AggregateRow;
    CsvTable<R> t;
    t.plain("method", [](const R& r) { return r.method; })
        .plain("airframe", [](const R& r) { return r.airframe; })
        .plain("obstacles", [](const R& r) { return r.obstacles; })
        .plain("episodes", [](const R& r) { return r.ag.episodes; })
        .plain("successes", [](const R& r) { return r.ag.successes; })
        .number("success_rate", [](const R& r) { return r.ag.success_rate; })
        .plain("strict_successes", [](const R& r) { return r.ag.strict_successes; })
        .number("strict_success_rate", [](const R& r) { return r.ag.strict_success_rate; })
        .number("crash_episode_rate", [](const R& r) { return r.ag.crash_episode_rate; });
    // Crashed UAVs by cause, then the UAVs still flying at the time limit.
    std::vector<std::string> causes = sim::crash_cause_names();
    causes.push_back("timeout");
    for (const std::string& c : causes) {
      t.number("crash_rate_" + c, [c](const R& r) {
        const auto it = r.ag.crash_rate.find(c);
        return it == r.ag.crash_rate.end() ? 0.0 : it->second;
      });
    }
    auto mean_ci_columns = [&t](const std::string& key, auto get) {
      t.number(key + "_mean", [get](const R& r) { return get(r).mean; })
          .number(key + "_ci95", [get](const R& r) { return get(r).ci95; })
          .plain(key + "_n", [get](const R& r) { return get(r).n; });
    };
    for (const metrics::MetricField& d : report_metrics()) {
      mean_ci_columns(d.key, [d](const R& r) -> const metrics::MeanCi& { return r.ag.*(d.mean); });
    }
    mean_ci_columns("decision_us", [](const R& r) -> const metrics::MeanCi& { return r.decision_us; });
    return t;
  }();
  return t;
}

using DoneMap =
    std::map<std::pair<std::string, std::string>, std::map<metrics::ScenarioKey, const metrics::EpisodeMetrics*>>;

// paired.csv and the report's paired section: the first method of the spec
// against each other one, on the scenarios both complete, per obstacle
// count, then pooled over the counts.
void write_paired(const EvalSpec& s, const DoneMap& done, std::string& md) {
  std::string csv = "airframe,method_a,method_b,obstacles,metric,pairs,mean_a,mean_b,diff_mean,diff_ci95\n";
  if (s.methods.size() < 2) {
    write_text_atomic(fs::path(s.out) / "paired.csv", csv);
    return;
  }
  const std::string& ref = s.methods.front();
  md += fmt::format("\n## Paired with {} on the scenarios both complete\n\n", ref);
  md += fmt::format("{} (the first method of the command) against each other method on the same "
                    "scenario seeds, counting only the scenarios both flew to success; difference = {} "
                    "- other, mean ± 95% confidence half-width over the pairs (Student t). Fewer than "
                    "{} pairs are too few to call two methods alike or different.\n",
                    ref, ref, kPairsForAgreement);
  auto values = [&](const std::string& method, const std::string& airframe, int obstacles,
                    double metrics::EpisodeMetrics::*f) {
    std::map<metrics::ScenarioKey, double> v;
    const auto it = done.find({method, airframe});
    if (it == done.end()) return v;
    for (const auto& [key, m] : it->second) {
      if (obstacles < 0 || key.first == obstacles) v[key] = m->*f;
    }
    return v;
  };
  for (const auto& a : s.airframes) {
    for (size_t k = 1; k < s.methods.size(); ++k) {
      const std::string& other = s.methods[k];
      md += fmt::format("\n**{}: {} against {}**\n\n| obstacles | pairs |", a, ref, other);
      for (const PairedMetric& pm : kPairedMetrics) md += fmt::format(" {0} {1} / {2} | {0} difference |", pm.title, ref, other);
      md += "\n|---|---|";
      for (size_t q = 0; q < std::size(kPairedMetrics); ++q) md += "---|---|";
      md += "\n";
      std::vector<int> counts(s.obstacles.begin(), s.obstacles.end());
      if (counts.size() > 1) counts.push_back(-1);  // pooled, beside the per-count rows
      for (int n : counts) {
        const std::string label = n < 0 ? "all (pooled)" : std::to_string(n);
        int pairs = 0;
        std::string row;
        for (const PairedMetric& pm : kPairedMetrics) {
          const metrics::Paired p = metrics::paired(values(ref, a, n, pm.value), values(other, a, n, pm.value));
          pairs = std::max(pairs, p.pairs);
          csv += fmt::format("{},{},{},{},{},{},{},{},{},{}\n", a, ref, other, n < 0 ? "all" : std::to_string(n),
                             pm.key, p.pairs, csv_number(p.mean_a), csv_number(p.mean_b), csv_number(p.diff.mean), csv_number(p.diff.ci95));
          if (p.pairs == 0) {
            row += " - | - |";
          } else {
            row += fmt::format(" {:.{}f} / {:.{}f} | {:+.{}f} ± {:.{}f} |", p.mean_a, pm.precision, p.mean_b,
                               pm.precision, p.diff.mean, pm.precision, p.diff.ci95, pm.precision);
          }
        }
        md += fmt::format("| {} | {} |{}\n", label, pairs, row);
      }
    }
  }
  write_text_atomic(fs::path(s.out) / "paired.csv", csv);
}

}  // namespace

void write_reports(const EvalSpec& s, const std::vector<EpisodeRow>& all_rows) {
  // Only the rows this spec asks for (an output directory may hold more).
  std::map<std::tuple<std::string, std::string, int>, Group> groups;
  std::map<std::pair<std::string, std::string>, Group> overall;
  // Successful episodes by (method, airframe) and scenario, for the paired comparisons.
  // (pointers into all_rows, which outlives the report).
  std::map<std::pair<std::string, std::string>, std::map<metrics::ScenarioKey, const metrics::EpisodeMetrics*>> done;
  auto wanted = [&](const EpisodeRow& r) {
    auto in = [](const auto& v, const auto& x) { return std::find(v.begin(), v.end(), x) != v.end(); };
    return in(s.methods, r.method) && in(s.airframes, r.airframe) && in(s.obstacles, r.obstacles) &&
           r.episode < s.episodes;
  };
  for (const auto& r : all_rows) {
    if (!wanted(r)) continue;
    Group& g = groups[{r.method, r.airframe, r.obstacles}];
    g.eps.push_back(r.m);
    g.decision_us.push_back(r.decision_us_per_uav);
    if (r.m.success) done[{r.method, r.airframe}][{r.obstacles, r.scenario_seed}] = &r.m;
    Group& o = overall[{r.method, r.airframe}];
    o.eps.push_back(r.m);
    o.decision_us.push_back(r.decision_us_per_uav);
  }

  // aggregate.csv: one row per method, airframe, obstacle count.
  std::string csv = aggregate_table().header() + "\n";
  for (const auto& a : s.airframes) {
    for (const auto& m : s.methods) {
      for (int n : s.obstacles) {
        const auto it = groups.find({m, a, n});
        if (it == groups.end()) continue;
        const AggregateRow row{m, a, n, metrics::aggregate(it->second.eps), metrics::mean_ci(it->second.decision_us)};
        csv += aggregate_table().row(row) + "\n";
      }
    }
  }
  write_text_atomic(fs::path(s.out) / "aggregate.csv", csv);

  // report.md
  std::string md = "# COADM evaluation report\n\n";
  const std::time_t now = std::time(nullptr);
  char date[64];
  std::strftime(date, sizeof date, "%Y-%m-%d %H:%M UTC", std::gmtime(&now));
  md += fmt::format("- command: `{}`\n- date: {}\n", s.command_line.empty() ? "coadm eval" : s.command_line, date);
  md += fmt::format("- scenario: {}, obstacle counts: {}, {} episode(s) per cell, scenario seeds {}..{} "
                    "(identical for every method)\n",
                    s.scenario, fmt::join(s.obstacles, ", "), s.episodes, s.seed,
                    s.seed + static_cast<uint64_t>(s.episodes) - 1);
  md += "- values are mean ± 95% confidence half-width (n = the episodes the mean averages); "
        "a rate shows its count out of the episodes (k/N); '-': no episode to average\n";
  md += "- averaged over the successful episodes only: CT (Eq. 14), extra distance (Eq. 15, flown "
        "distance minus the straight line between the same start and end points: 0 for a straight "
        "flight), curvature (Eq. 16, 17), VSSIM/SSIM (Eq. 18), formation RMSE and the largest "
        "edge-length error. A failed episode's record is cut short and its similarity counts only "
        "frames where every UAV still flies, so it would score a swarm that crashes early as the best\n";
  md += fmt::format("- strict success: every UAV at its goal, no collision, and every pairwise distance "
                    "within {:.0f}% of the reference formation's over the frames where all UAVs fly after "
                    "the first {:.0f} s (after RSC, arXiv 2606.04248)\n",
                    100 * metrics::kStrictEdgeError, metrics::kStrictSettleS);
  md += "- averaged over all episodes: success and crash rates, minimum separation, decision time\n\n";

  md += "## Average formation similarity (Table 5 layout)\n\n";
  md += "VSSIM = 1 - SSIM of the pairwise-distance vectors against the reference formation: closer "
        "to 0 is better. Pooled over the successful episodes of all obstacle counts ('-': the "
        "method has no successful episode): methods that succeed at different counts are pooled "
        "over different episodes, so compare them per count and paired (below), not here.\n\n";
  md += "| Type | Algorithm | VSSIM | SSIM | success | episodes with a crash | decision time per UAV [us] |\n";
  md += "|---|---|---|---|---|---|---|\n";
  for (const auto& a : s.airframes) {
    for (const auto& m : s.methods) {
      const auto it = overall.find({m, a});
      if (it == overall.end()) continue;
      const metrics::AggregateMetrics ag = metrics::aggregate(it->second.eps);
      md += fmt::format("| {} | {} | {} | {} | {} | {} | {} |\n", a, m, cell(ag.vssim, 3),
                        cell(ag.ssim, 3), rate_cell(ag.success_rate, ag.episodes),
                        rate_cell(ag.crash_episode_rate, ag.episodes),
                        cell(metrics::mean_ci(it->second.decision_us), 1));
    }
  }

  auto per_obstacle_table = [&](const std::string& title, auto value) {
    md += "\n### " + title + "\n\n";
    for (const auto& a : s.airframes) {
      md += fmt::format("**{}**\n\n| method | {} |\n|---|", a, fmt::join(s.obstacles, " | "));
      for (size_t k = 0; k < s.obstacles.size(); ++k) md += "---|";
      md += "\n";
      for (const auto& m : s.methods) {
        md += "| " + m + " |";
        for (int n : s.obstacles) {
          const auto it = groups.find({m, a, n});
          md += " " + (it == groups.end() ? std::string("-") : value(it->second)) + " |";
        }
        md += "\n";
      }
      md += "\n";
    }
  };
  md += "\n## Against the number of obstacles\n";
  per_obstacle_table("Success rate", [](const Group& g) {
    const metrics::AggregateMetrics ag = metrics::aggregate(g.eps);
    return rate_cell(ag.success_rate, ag.episodes);
  });
  per_obstacle_table("Strict success rate (formation edges within 10%, no collision)", [](const Group& g) {
    const metrics::AggregateMetrics ag = metrics::aggregate(g.eps);
    return rate_cell(ag.strict_success_rate, ag.episodes);
  });
  per_obstacle_table("UAVs lost (crashes by cause) or late (timeout), share of all UAVs", [](const Group& g) {
    const metrics::AggregateMetrics ag = metrics::aggregate(g.eps);
    std::string out;
    for (const auto& [cause, rate] : ag.crash_rate) {
      if (rate > 0) out += fmt::format("{}{} {:.0f}%", out.empty() ? "" : ", ", cause, 100 * rate);
    }
    return out.empty() ? std::string("none") : out;
  });
  for (const metrics::MetricField& d : report_metrics()) {
    per_obstacle_table(std::string(d.title) + (d.unit[0] ? fmt::format(" [{}]", d.unit) : "") +
                           (d.successful_only ? ", successful episodes" : ", all episodes"),
                       [&](const Group& g) { return cell(metrics::aggregate(g.eps).*(d.mean), d.precision); });
  }

  write_paired(s, done, md);

  // Plots (Fig. 7-10 layout), drawn by scripts/plot_eval.py.
  bool plotted = false;
  if (s.plots) {
    plotted = run_plot_script("plot_eval.py", {s.out});
  }
  if (plotted) {
    md += "\n## Plots\n\n";
    for (const char* p : {"completion_time", "extra_distance", "curvature", "vssim", "success"}) {
      md += fmt::format("![{0}]({0}.png)\n", p);
    }
  }
  write_text_atomic(fs::path(s.out) / "report.md", md);
}

}  // namespace coadm::eval
