#include "eval/evaluation.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

#include "core/error.hpp"
#include "eval/paper.hpp"
#include "eval/registry.hpp"

namespace coadm::eval {

namespace fs = std::filesystem;

namespace {

EvalSpec small_spec(const std::string& dir) {
  EvalSpec s;
  s.methods = {"apfcp", "reference"};
  s.airframes = {"multirotor"};
  s.obstacles = {5, 10};
  s.episodes = 2;
  s.seed = 3;
  s.out = (fs::temp_directory_path() / dir).string();
  s.plots = false;
  fs::remove_all(s.out);
  return s;
}

std::string read(const fs::path& p) {
  std::ifstream in(p);
  return std::string((std::istreambuf_iterator<char>(in)), {});
}

std::string error_of(const EvalSpec& s) {
  try {
    validate_spec(s);
  } catch (const UserError& e) {
    return e.what();
  }
  return "";
}

// A synthetic episode of 7 UAVs: a success, or a crash early in the flight
// whose short all-flying record scores a near-perfect formation.
metrics::EpisodeMetrics episode(bool success, double vssim, double curvature) {
  metrics::EpisodeMetrics m;
  m.n_uav = 7;
  m.success = success;
  m.end = success ? "success" : "crash";
  m.uavs_done = success ? 7 : 0;
  m.uavs_crashed = success ? 0 : 7;
  m.crashes["obstacle"] = m.uavs_crashed;
  m.duration_s = success ? 60.0 : 4.0;
  m.completion_time_s = success ? 55.0 : std::nan("");
  m.extra_distance_m = success ? 30.0 : 1.0;
  m.extra_distance_per_uav_m = m.extra_distance_m / 7;
  m.path_length_m = 100;
  m.curvature_mean_inv_m = curvature;
  m.curvature_normalized_mean = success ? 0.1 : -0.9;
  m.vssim = vssim;
  m.ssim = 1 - vssim;
  m.min_separation_m = success ? 3.0 : 0.5;
  m.formation_rmse_m = success ? 2.0 : 0.1;
  return m;
}

EpisodeRow row(const std::string& method, int obstacles, int ep, const metrics::EpisodeMetrics& m) {
  EpisodeRow r;
  r.method = method;
  r.airframe = "multirotor";
  r.obstacles = obstacles;
  r.episode = ep;
  r.scenario_seed = 1 + static_cast<uint64_t>(ep);
  r.m = m;
  r.decision_us_per_uav = 10.0 + ep;
  return r;
}

// "steady" succeeds everywhere, "crasher" crashes in every episode (with the
// best VSSIM and curvature of all), "mixed" succeeds at 5 obstacles only.
struct SyntheticEval {
  EvalSpec spec;
  std::vector<EpisodeRow> rows;
  SyntheticEval() {
    spec.methods = {"steady", "crasher", "mixed"};
    spec.airframes = {"multirotor"};
    spec.obstacles = {5, 10};
    spec.episodes = 2;
    spec.plots = false;
    spec.out = (fs::temp_directory_path() / "coadm_eval_synthetic").string();
    fs::remove_all(spec.out);
    fs::create_directories(spec.out);
    for (int n : spec.obstacles) {
      for (int e = 0; e < 2; ++e) {
        rows.push_back(row("steady", n, e, episode(true, 0.2 + 0.1 * e, 0.02)));
        rows.push_back(row("crasher", n, e, episode(false, 0.001, 0.0001)));
        rows.push_back(row("mixed", n, e, episode(n == 5, n == 5 ? 0.3 : 0.002, 0.03)));
      }
    }
  }
};

std::vector<std::string> csv_cells(const std::string& line) {
  std::vector<std::string> out;
  std::stringstream ss(line);
  for (std::string c; std::getline(ss, c, ',');) out.push_back(c);
  return out;
}

// aggregate.csv as column name -> value, one map per data row.
std::vector<std::map<std::string, std::string>> read_aggregate(const fs::path& p) {
  std::ifstream in(p);
  std::string line;
  std::getline(in, line);
  const auto head = csv_cells(line);
  std::vector<std::map<std::string, std::string>> rows;
  while (std::getline(in, line)) {
    const auto c = csv_cells(line);
    EXPECT_EQ(c.size(), head.size()) << line;
    std::map<std::string, std::string> r;
    for (size_t k = 0; k < head.size() && k < c.size(); ++k) r[head[k]] = c[k];
    rows.push_back(r);
  }
  return rows;
}

std::string line_with(const std::string& text, const std::string& start) {
  const size_t p = text.find(start);
  if (p == std::string::npos) return "";
  return text.substr(p, text.find('\n', p) - p);
}

}  // namespace

TEST(Registry, KnowsEveryBuiltInMethodAndNamesUnknownOnes) {
  for (const char* m : {"apfcp", "appatt", "pico", "orca", "reference"}) {
    EXPECT_TRUE(methods().contains(m)) << m;
    EXPECT_NE(methods().make(m, {}), nullptr) << m;
  }
  // The learned method is registered and needs its actor file.
  ASSERT_TRUE(methods().contains("coadm"));
  EXPECT_TRUE(methods().find("coadm").needs_policy_file);
  try {
    methods().find("qmix-nonexistent");
    FAIL();
  } catch (const UserError& e) {
    EXPECT_NE(std::string(e.what()).find("unknown method 'qmix-nonexistent' (available: apfcp"),
              std::string::npos)
        << e.what();
  }
}

TEST(Evaluation, RunsEveryCombinationOnIdenticalSeedsAndWritesReports) {
  const EvalSpec s = small_spec("coadm_eval_run");
  const EvalSummary r = run_evaluation(s);
  EXPECT_EQ(r.total, 8);
  EXPECT_EQ(r.ran, 8);
  const auto rows = read_episodes_csv((fs::path(s.out) / "episodes.csv").string());
  ASSERT_EQ(rows.size(), 8u);
  // Episode e flies scenario seed + e for every method.
  for (const auto& row : rows) EXPECT_EQ(row.scenario_seed, s.seed + static_cast<uint64_t>(row.episode));
  const std::string agg = read(fs::path(s.out) / "aggregate.csv");
  EXPECT_NE(agg.find("\napfcp,multirotor,5,2,"), std::string::npos) << agg;
  EXPECT_NE(agg.find("\nreference,multirotor,10,2,"), std::string::npos) << agg;
  const std::string md = read(r.report);
  EXPECT_NE(md.find("| multirotor | apfcp |"), std::string::npos) << md;
  EXPECT_NE(md.find("Task completion time CT (Eq. 14)"), std::string::npos);
  EXPECT_NE(md.find("Formation dissimilarity VSSIM"), std::string::npos);
}

TEST(Evaluation, InterruptedRunKeepsCompleteRowsAndResumes) {
  const EvalSpec s = small_spec("coadm_eval_resume");
  run_evaluation(s);
  const fs::path csv = fs::path(s.out) / "episodes.csv";
  const std::string full = read(csv);
  const auto all = read_episodes_csv(csv.string());
  // Cut the file in the middle of the 4th data row, as a killed run would.
  size_t pos = 0;
  for (int k = 0; k < 4; ++k) pos = full.find('\n', pos) + 1;
  const std::string torn = full.substr(0, pos + 20);
  std::ofstream(csv, std::ios::trunc | std::ios::binary) << torn;
  EXPECT_EQ(read_episodes_csv(csv.string()).size(), 3u);  // the torn row is not read
  const EvalSummary r = run_evaluation(s);
  EXPECT_EQ(r.resumed, 3);
  EXPECT_EQ(r.ran, 5);
  const auto rows = read_episodes_csv(csv.string());
  ASSERT_EQ(rows.size(), 8u);
  // Deterministic: the resumed rows equal the uninterrupted ones (but wall time).
  auto key = [](const EpisodeRow& x) { return x.method + x.airframe + std::to_string(x.obstacles) + std::to_string(x.episode); };
  for (const auto& a : all) {
    bool found = false;
    for (const auto& b : rows) {
      if (key(a) != key(b)) continue;
      found = true;
      EXPECT_EQ(a.m.end, b.m.end);
      EXPECT_DOUBLE_EQ(a.m.path_length_m, b.m.path_length_m) << key(a);
    }
    EXPECT_TRUE(found) << key(a);
  }
}

TEST(Evaluation, BadInputIsRejectedBeforeRunning) {
  EvalSpec s = small_spec("coadm_eval_bad");
  s.obstacles.clear();
  EXPECT_NE(error_of(s).find("obstacle list is empty"), std::string::npos);
  s = small_spec("coadm_eval_bad");
  s.methods = {"apfcp", "nosuch"};
  EXPECT_NE(error_of(s).find("unknown method 'nosuch'"), std::string::npos);
  s = small_spec("coadm_eval_bad");
  s.params["apfcp"] = "/nonexistent/apfcp.yaml";
  EXPECT_NE(error_of(s).find("/nonexistent/apfcp.yaml"), std::string::npos);
  s = small_spec("coadm_eval_bad");
  s.airframes = {"glider"};
  EXPECT_NE(error_of(s).find("unknown airframe 'glider'"), std::string::npos);
  s = small_spec("coadm_eval_bad");
  s.obstacles = {5000};
  EXPECT_NE(error_of(s).find("of 5000 obstacles"), std::string::npos);
  EXPECT_FALSE(fs::exists(fs::path(s.out) / "episodes.csv"));
  // A learned method needs a readable policy file.
  MethodRegistry reg;
  reg.add({"learned", "test", true, [](const MethodArgs&) -> std::unique_ptr<sim::Policy> { return nullptr; }});
  MethodArgs a;
  a.policy_file = "/nonexistent/actor.pt";
  try {
    reg.make("learned", a);
    FAIL();
  } catch (const UserError& e) {
    EXPECT_NE(std::string(e.what()).find("cannot read policy file '/nonexistent/actor.pt'"), std::string::npos);
  }
}

TEST(Report, QualityMetricsAverageTheSuccessfulEpisodesOnly) {
  const SyntheticEval ev;
  std::vector<metrics::EpisodeMetrics> crasher, steady, mixed;
  for (const auto& r : ev.rows) {
    (r.method == "crasher" ? crasher : r.method == "steady" ? steady : mixed).push_back(r.m);
  }
  const metrics::AggregateMetrics c = metrics::aggregate(crasher);
  EXPECT_EQ(c.episodes, 4);
  EXPECT_EQ(c.successes, 0);
  for (const metrics::MeanCi* v : {&c.completion_time_s, &c.extra_distance_m, &c.extra_distance_per_uav_m,
                                   &c.curvature_mean_inv_m, &c.curvature_normalized_mean, &c.vssim,
                                   &c.ssim, &c.formation_rmse_m}) {
    EXPECT_EQ(v->n, 0);
  }
  EXPECT_EQ(c.min_separation_m.n, 4);  // a safety figure: every episode
  EXPECT_DOUBLE_EQ(c.min_separation_m.mean, 0.5);
  const metrics::AggregateMetrics m = metrics::aggregate(mixed);
  EXPECT_EQ(m.vssim.n, 2);
  EXPECT_DOUBLE_EQ(m.vssim.mean, 0.3);  // not pulled down by the crashed episodes' 0.002
  EXPECT_EQ(m.curvature_normalized_mean.n, 2);
  EXPECT_DOUBLE_EQ(m.curvature_normalized_mean.mean, 0.1);
  EXPECT_EQ(m.extra_distance_m.n, 2);
  EXPECT_DOUBLE_EQ(m.extra_distance_m.mean, 30.0);
  EXPECT_EQ(m.formation_rmse_m.n, 2);
  EXPECT_EQ(m.min_separation_m.n, 4);
  EXPECT_DOUBLE_EQ(m.success_rate, 0.5);
  const metrics::AggregateMetrics s = metrics::aggregate(steady);
  EXPECT_EQ(s.vssim.n, 4);
  EXPECT_NEAR(s.vssim.mean, 0.25, 1e-12);
}

TEST(Report, FailedEpisodesShowNoMeanAndEveryMeanHasItsN) {
  const SyntheticEval ev;
  write_reports(ev.spec, ev.rows);
  const std::string md = read(fs::path(ev.spec.out) / "report.md");
  EXPECT_EQ(md.find("nan"), std::string::npos) << md;
  // Table 5: the crasher has no VSSIM or SSIM at all (not its 0.001).
  EXPECT_EQ(line_with(md, "| multirotor | crasher |"),
            "| multirotor | crasher | - | - | 0% (0/4) | 100% (4/4) | 10.5 ± 0.9 (n=4) |")
      << md;
  EXPECT_EQ(line_with(md, "| multirotor | steady |"),
            "| multirotor | steady | 0.250 ± 0.092 (n=4) | 0.750 ± 0.092 (n=4) | 100% (4/4) | 0% (0/4) | "
            "10.5 ± 0.9 (n=4) |")
      << md;
  EXPECT_NE(line_with(md, "| multirotor | mixed |").find("| 0.300 ± 0.000 (n=2) |"), std::string::npos) << md;
  // Per obstacle count: '-' where no episode succeeded, the n of every mean.
  const size_t vs = md.find("### Formation dissimilarity VSSIM = 1 - SSIM (Eq. 18), successful episodes");
  ASSERT_NE(vs, std::string::npos) << md;
  const std::string table = md.substr(vs);
  EXPECT_EQ(line_with(table, "| crasher |"), "| crasher | - | - |");
  EXPECT_EQ(line_with(table, "| mixed |"), "| mixed | 0.3000 ± 0.0000 (n=2) | - |");
  const size_t curv = md.find("### Mean trajectory curvature (Eq. 16) [1/m], successful episodes");
  ASSERT_NE(curv, std::string::npos) << md;
  EXPECT_EQ(line_with(md.substr(curv), "| crasher |"), "| crasher | - | - |");
  const size_t ct = md.find("### Task completion time CT (Eq. 14) [s], successful episodes");
  ASSERT_NE(ct, std::string::npos) << md;
  EXPECT_EQ(line_with(md.substr(ct), "| steady |"), "| steady | 55.0 ± 0.0 (n=2) | 55.0 ± 0.0 (n=2) |");
  EXPECT_NE(md.find("### Extra flight distance, swarm sum (Eq. 15) [m], successful episodes"),
            std::string::npos);
  const size_t sep = md.find("### Minimum separation [m], all episodes");
  ASSERT_NE(sep, std::string::npos) << md;
  EXPECT_EQ(line_with(md.substr(sep), "| crasher |"), "| crasher | 0.50 ± 0.00 (n=2) | 0.50 ± 0.00 (n=2) |");
  const size_t sr = md.find("### Success rate");
  ASSERT_NE(sr, std::string::npos);
  EXPECT_EQ(line_with(md.substr(sr), "| mixed |"), "| mixed | 100% (2/2) | 0% (0/2) |");
  // The report says which episodes each mean averages.
  EXPECT_NE(md.find("averaged over the successful episodes only: CT (Eq. 14), extra distance (Eq. 15"),
            std::string::npos);

  // aggregate.csv: n beside every mean, nan (never a failed episode's value) where n = 0.
  const auto agg = read_aggregate(fs::path(ev.spec.out) / "aggregate.csv");
  ASSERT_EQ(agg.size(), 6u);
  int checked = 0;
  for (const auto& r : agg) {
    for (const char* stem : {"completion_time_s", "extra_distance_m", "curvature_mean_inv_m", "vssim", "ssim",
                             "formation_rmse_m", "min_separation_m"}) {
      ASSERT_TRUE(r.count(std::string(stem) + "_n")) << stem;
    }
    ASSERT_TRUE(r.count("decision_us_n"));
    EXPECT_EQ(r.at("decision_us_n"), "2");
    if (r.at("method") == "crasher" || (r.at("method") == "mixed" && r.at("obstacles") == "10")) {
      EXPECT_EQ(r.at("successes"), "0");
      for (const char* stem : {"completion_time_s", "curvature_mean_inv_m", "vssim", "ssim"}) {
        EXPECT_EQ(r.at(std::string(stem) + "_n"), "0") << stem;
        EXPECT_EQ(r.at(std::string(stem) + "_mean"), "nan") << stem;
      }
      EXPECT_EQ(r.at("min_separation_m_n"), "2");
      ++checked;
    } else {
      EXPECT_EQ(r.at("successes"), "2");
      EXPECT_EQ(r.at("vssim_n"), "2");
      EXPECT_NE(r.at("vssim_mean"), "nan");
    }
  }
  EXPECT_EQ(checked, 3);
}

// scripts/plot_eval.py draws only points whose mean averages some episode.
TEST(Report, PlotsLeaveOutPointsWithoutEpisodes) {
  if (std::system("/usr/bin/python3 -c pass >/dev/null 2>&1") != 0) GTEST_SKIP() << "no /usr/bin/python3";
  const SyntheticEval ev;
  write_reports(ev.spec, ev.rows);
  const fs::path out = fs::path(ev.spec.out) / "series.txt";
  const std::string cmd = std::string("/usr/bin/python3 -B -c \"import csv, sys; sys.path.insert(0, '") +
                          COADM_SOURCE_DIR + "/scripts'); import plot_eval\n"
                          "rows = list(csv.DictReader(open('" + ev.spec.out + "/aggregate.csv')))\n"
                          "for m in ['steady', 'crasher', 'mixed']:\n"
                          "  for s in ['vssim', 'completion_time_s', 'curvature_mean_inv_m', 'success_rate']:\n"
                          "    x, y, e = plot_eval.series(rows, 'multirotor', m, s)\n"
                          "    print(m, s, x, ['%.4g' % v for v in y])\n\" > '" + out.string() + "'";
  ASSERT_EQ(std::system(cmd.c_str()), 0) << cmd;
  const std::string got = read(out);
  EXPECT_NE(got.find("steady vssim [5, 10] ['0.25', '0.25']"), std::string::npos) << got;
  EXPECT_NE(got.find("crasher vssim [] []"), std::string::npos) << got;
  EXPECT_NE(got.find("crasher completion_time_s [] []"), std::string::npos) << got;
  EXPECT_NE(got.find("crasher curvature_mean_inv_m [] []"), std::string::npos) << got;
  EXPECT_NE(got.find("mixed vssim [5] ['0.3']"), std::string::npos) << got;
  EXPECT_NE(got.find("mixed curvature_mean_inv_m [5] ['0.03']"), std::string::npos) << got;
  // A rate of 0 is a value: every episode counts.
  EXPECT_NE(got.find("crasher success_rate [5, 10] ['0', '0']"), std::string::npos) << got;
  EXPECT_NE(got.find("mixed success_rate [5, 10] ['1', '0']"), std::string::npos) << got;
}

TEST(Evaluation, ADirectoryOfAnotherRunIsNotResumed) {
  EvalSpec s = small_spec("coadm_eval_other_run");
  run_evaluation(s);
  const fs::path csv = fs::path(s.out) / "episodes.csv";
  const std::string before = read(csv);
  // Another first seed: its rows would carry other scenarios under the same keys.
  EvalSpec other = s;
  other.seed = s.seed + 100;
  try {
    run_evaluation(other);
    FAIL() << "a run with another seed resumed the directory";
  } catch (const UserError& e) {
    EXPECT_NE(std::string(e.what()).find("another run"), std::string::npos) << e.what();
  }
  // Rows without an identity (an older tool) are refused as well.
  fs::remove(fs::path(s.out) / "run_identity.txt");
  EXPECT_THROW(run_evaluation(s), UserError);
  EXPECT_EQ(read(csv), before);
}

TEST(Evaluation, ForeignCsvIsNotOverwritten) {
  const EvalSpec s = small_spec("coadm_eval_foreign");
  fs::create_directories(s.out);
  std::ofstream(fs::path(s.out) / "episodes.csv") << "a,b,c\n1,2,3\n";
  EXPECT_THROW(run_evaluation(s), UserError);
  EXPECT_EQ(read(fs::path(s.out) / "episodes.csv"), "a,b,c\n1,2,3\n");
}

}  // namespace coadm::eval

namespace coadm::eval {

// One table of fields (metrics::metric_fields) drives every record: each
// field has its column in episodes.csv and round-trips through it, has its
// key in the episode and aggregate JSON, its aggregate.csv columns and, when
// it has a title, its report table; its flags decide which episodes it averages.
TEST(Schema, EveryMetricFieldDrivesCsvJsonAggregatesAndReports) {
  EpisodeRow r;
  r.method = "apfcp";
  r.airframe = "multirotor";
  r.obstacles = 10;
  r.m.end = "success";
  r.m.success = true;
  r.m.uavs_done = 7;
  double v = 1.25;
  for (const metrics::MetricField& f : metrics::metric_fields()) r.m.*f.value = (v += 1.0);
  const std::string header = episodes_csv_header();
  const fs::path dir = fs::temp_directory_path() / "coadm_schema_test";
  fs::remove_all(dir);
  fs::create_directories(dir);
  std::ofstream(dir / "episodes.csv") << header << "\n" << to_csv(r) << "\n";
  const std::vector<EpisodeRow> back = read_episodes_csv((dir / "episodes.csv").string());
  ASSERT_EQ(back.size(), 1u);
  const nlohmann::json ej = metrics::to_json(r.m);
  const metrics::AggregateMetrics failed_only = metrics::aggregate({[&] {
    metrics::EpisodeMetrics m = r.m;
    m.success = false;
    m.end = "crash";
    return m;
  }()});
  const nlohmann::json aj = metrics::to_json(metrics::aggregate({r.m}));
  EvalSpec spec;
  spec.methods = {"apfcp"};
  spec.airframes = {"multirotor"};
  spec.obstacles = {10};
  spec.episodes = 1;
  spec.out = dir.string();
  spec.plots = false;
  write_reports(spec, back);
  std::ifstream agg_in(dir / "aggregate.csv"), md_in(dir / "report.md");
  const std::string agg((std::istreambuf_iterator<char>(agg_in)), std::istreambuf_iterator<char>());
  const std::string md((std::istreambuf_iterator<char>(md_in)), std::istreambuf_iterator<char>());
  for (const metrics::MetricField& f : metrics::metric_fields()) {
    SCOPED_TRACE(f.key);
    EXPECT_NE(header.find(std::string(",") + f.key + ","), std::string::npos);
    EXPECT_DOUBLE_EQ(back[0].m.*f.value, r.m.*f.value);
    ASSERT_TRUE(ej.contains(f.key));
    EXPECT_DOUBLE_EQ(ej[f.key].get<double>(), r.m.*f.value);
    if (!f.mean) continue;
    EXPECT_TRUE(aj.contains(f.key));
    EXPECT_NE(agg.find(std::string(f.key) + "_mean"), std::string::npos);
    if (f.title) {
      EXPECT_NE(md.find(f.title), std::string::npos);
    }
    // A failed episode counts only for the fields that average every episode.
    EXPECT_EQ((failed_only.*f.mean).n, f.successful_only ? 0 : 1);
  }
}

}  // namespace coadm::eval

namespace coadm::eval {

// The report's paired section compares the first method with each other one
// on the scenarios both complete, per obstacle count and pooled beside them;
// paired.csv holds the same numbers.
TEST(Report, PairedComparisonOnTheScenariosBothComplete) {
  const fs::path dir = fs::temp_directory_path() / "coadm_paired_report_test";
  fs::remove_all(dir);
  fs::create_directories(dir);
  EvalSpec spec;
  spec.methods = {"learned", "planner"};
  spec.airframes = {"multirotor"};
  spec.obstacles = {10, 20};
  spec.episodes = 3;
  spec.out = dir.string();
  spec.plots = false;
  std::vector<EpisodeRow> rows;
  auto add = [&](const std::string& method, int obstacles, int e, bool success, double vssim, double ct) {
    metrics::EpisodeMetrics m = episode(success, vssim, 0.01);
    m.completion_time_s = success ? ct : std::nan("");
    rows.push_back(row(method, obstacles, e, m));
  };
  // 10 obstacles: the learned method completes episodes 0-2, the planner
  // 0 and 1 only; pairs 0, 1. Pooled over different episodes the
  // learned method's VSSIM would be 0.2, the planner's 0.4.
  add("learned", 10, 0, true, 0.1, 30);
  add("learned", 10, 1, true, 0.2, 32);
  add("learned", 10, 2, true, 0.3, 90);
  add("planner", 10, 0, true, 0.3, 25);
  add("planner", 10, 1, true, 0.5, 26);
  add("planner", 10, 2, false, 0.001, 0);
  // 20 obstacles: one pair (episode 1).
  add("learned", 20, 0, false, 0.001, 0);
  add("learned", 20, 1, true, 0.4, 40);
  add("planner", 20, 0, true, 0.2, 30);
  add("planner", 20, 1, true, 0.3, 31);
  write_reports(spec, rows);
  const std::string md = read(dir / "report.md"), csv = read(dir / "paired.csv");
  EXPECT_NE(md.find("## Paired with learned on the scenarios both complete"), std::string::npos) << md;
  EXPECT_NE(md.find("multirotor: learned against planner"), std::string::npos) << md;
  // VSSIM at 10: (0.1, 0.3) and (0.2, 0.5): means 0.15 / 0.4, difference -0.25.
  EXPECT_NE(md.find("| 10 | 2 | 0.150 / 0.400 | -0.250 ±"), std::string::npos) << md;
  EXPECT_NE(md.find("| 20 | 1 | 0.400 / 0.300 | +0.100 ± 0.000 |"), std::string::npos) << md;
  EXPECT_NE(md.find("| all (pooled) | 3 |"), std::string::npos) << md;
  EXPECT_NE(csv.find("multirotor,learned,planner,10,vssim,2,0.15,0.4,-0.25,"), std::string::npos) << csv;
  EXPECT_NE(csv.find("multirotor,learned,planner,10,completion_time_s,2,31,25.5,5.5,"), std::string::npos) << csv;
  EXPECT_NE(csv.find("multirotor,learned,planner,all,vssim,3,"), std::string::npos) << csv;
  // Strict success is reported beside the plain one.
  EXPECT_NE(md.find("Strict success rate"), std::string::npos) << md;
  const std::string agg = read(dir / "aggregate.csv");
  EXPECT_NE(agg.find("strict_success_rate"), std::string::npos) << agg;
  fs::remove_all(dir);
}

// paper.md says "agrees with the paper" only from paired comparisons with at
// least 10 pairs per obstacle count, and only when COADM's formation is better
// than every other method's on them.
TEST(PaperReport, WordsComeFromPairsOfTenOrMore) {
  const fs::path dir = fs::temp_directory_path() / "coadm_paper_words_test";
  auto report = [&](int episodes, double pico_vssim) {
    fs::remove_all(dir);
    fs::create_directories(dir / "eval");
    std::string csv = episodes_csv_header() + "\n";
    for (const std::string& m : paper_methods()) {
      for (int e = 0; e < episodes; ++e) {
        // COADM 0.10 +- 0.01, PICO as given, the others 0.30.
        const double v = m == "coadm" ? 0.10 + 0.01 * (e % 3) : m == "pico" ? pico_vssim + 0.01 * (e % 2) : 0.30;
        csv += to_csv(row(m, 20, e, episode(true, v, 0.01))) + "\n";
      }
    }
    std::ofstream(dir / "eval" / "episodes.csv") << csv;
    PaperPlan plan;
    plan.out = dir.string();
    plan.episodes = episodes;
    plan.obstacles = {20};
    plan.plots = false;
    write_paper_report(plan);
    return read(dir / "paper.md");
  };
  const std::string better = report(12, 0.30);
  EXPECT_NE(better.find("**multirotor, 20 obstacles** (VSSIM paired on the scenarios both complete, COADM - other): "
                        "agrees with the paper"),
            std::string::npos)
      << better;
  EXPECT_NE(better.find("pico (-0.195 ± "), std::string::npos) << better;
  EXPECT_NE(better.find("| multirotor | 20 | pico | 12 | -0.195 ±"), std::string::npos) << better;
  // PICO's formation as good as COADM's: no agreement, PICO named as alike.
  const std::string alike = report(12, 0.10);
  EXPECT_EQ(alike.find("agrees with the paper:"), std::string::npos) << alike;
  EXPECT_NE(alike.find("Indistinguishable from pico"), std::string::npos) << alike;
  EXPECT_NE(alike.find("Does not agree with the paper"), std::string::npos) << alike;
  // Nine pairs are too few for words, however large the difference.
  const std::string few = report(9, 0.30);
  EXPECT_EQ(few.find("agrees with the paper:"), std::string::npos) << few;
  EXPECT_NE(few.find("no method shares 10 successful scenarios with COADM"), std::string::npos) << few;
  fs::remove_all(dir);
}

}  // namespace coadm::eval
