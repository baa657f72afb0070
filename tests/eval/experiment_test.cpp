#include "eval/experiment.hpp"

#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "core/error.hpp"

namespace coadm::eval {

namespace fs = std::filesystem;

namespace {
const char* kHeader =
    "wall_s,env_steps,episodes,updates,eval_episodes,success_rate,uav_done_rate,crash_rate,return_mean,"
    "completion_time_s,vssim,extra_distance_m,curvature_inv_m\n";

// A finished run directory with evaluations (wall_s, env_steps, success, return, vssim);
// updates are a tenth of the decisions.
void make_run(const fs::path& dir, const std::vector<std::array<double, 5>>& evals) {
  fs::create_directories(dir);
  std::ofstream f(dir / "eval.csv");
  f << kHeader;
  for (const auto& e : evals) {
    f << e[0] << "," << e[1] << ",10," << e[1] / 10 << ",10," << e[2] << ",0.9,0.1," << e[3] << ",25.0," << e[4]
      << ",10,0.1\n";
  }
  std::ofstream(dir / "done") << "ok\n";
}

std::string slurp(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}
}  // namespace

TEST(Experiment, RunOutcomeFindsTheFirstEvaluationAtTheThreshold) {
  const fs::path d = fs::temp_directory_path() / "coadm_experiment_outcome";
  fs::remove_all(d);
  make_run(d, {{{60, 1000, 0.5, 10, 0.2}}, {{120, 2000, 0.8, 20, 0.1}}, {{180, 3000, 0.0, 5, 0.3}}});
  const RunOutcome o = read_run_outcome((d / "eval.csv").string(), 0.8);
  EXPECT_EQ(o.evaluations, 3);
  EXPECT_DOUBLE_EQ(o.time_to_threshold_s, 120);
  EXPECT_EQ(o.decisions_to_threshold, 2000);
  EXPECT_DOUBLE_EQ(o.final_success, 0.0);
  EXPECT_DOUBLE_EQ(o.final_return, 5);
  EXPECT_EQ(o.final_successes, 0);
  EXPECT_TRUE(std::isnan(o.final_vssim));  // no successful episode at the end: no VSSIM
  const RunOutcome never = read_run_outcome((d / "eval.csv").string(), 0.9);
  EXPECT_LT(never.time_to_threshold_s, 0);
  std::ofstream(d / "bad.csv") << "a,b\n1,2\n";
  EXPECT_THROW(read_run_outcome((d / "bad.csv").string(), 0.8), UserError);
  // A count that is no whole number (found by the CSV fuzz target: a nan
  // converted to an integer, undefined behaviour) is refused by column.
  std::string text = slurp(d / "eval.csv");
  const size_t row = text.rfind("\n180,3000,");
  ASSERT_NE(row, std::string::npos);
  for (const char* bad : {"nan", "-5", "1e300"}) {
    std::string t = text;
    t.replace(row + 5, 4, bad);
    std::ofstream(d / "nan.csv") << t;
    try {
      read_run_outcome((d / "nan.csv").string(), 0.8);
      ADD_FAILURE() << bad << " was read as a count";
    } catch (const UserError& e) {
      EXPECT_NE(std::string(e.what()).find("env_steps"), std::string::npos) << e.what();
    }
  }
}

// Two arms of two seeds: the summary averages the seeds, the dual pool's
// effect is computed as the paper states it, an arm that never reached the
// threshold shows '-'.
TEST(Experiment, ResultsAverageTheSeedsAndCompareTheDualPoolWithThePaper) {
  const fs::path out = fs::temp_directory_path() / "coadm_experiment_results";
  fs::remove_all(out);
  fs::create_directories(out);
  std::ofstream(out / "c.yaml") << "gamma: 0.99\n";
  AblationPlan p;
  p.config = (out / "c.yaml").string();
  p.seeds = 2;
  p.parts = {"dual-pool", "credit"};
  p.out = out.string();
  p.plots = false;
  make_run(out / "full" / "seed-1", {{{60, 1000, 0.8, 30, 0.1}}});
  make_run(out / "full" / "seed-2", {{{30, 500, 0.6, 10, 0.3}}, {{120, 2000, 1.0, 50, 0.1}}});
  make_run(out / "no-dual-pool" / "seed-1", {{{100, 2000, 0.8, 20, 0.2}}});
  make_run(out / "no-dual-pool" / "seed-2", {{{140, 3000, 0.9, 20, 0.2}}});
  make_run(out / "no-credit" / "seed-1", {{{100, 2000, 0.5, 20, 0.2}}});
  make_run(out / "no-credit" / "seed-2", {{{100, 2000, 0.7, 20, 0.2}}});
  std::ofstream(out / "lever.yaml") << "gamma: 0.9\n";
  p.levers = {{"lever", (out / "lever.yaml").string()}};
  make_run(out / "lever" / "seed-1", {{{100, 2000, 0.4, 20, 0.2}}});
  write_ablation_results(p);
  const std::string runs = slurp(out / "runs.csv");
  EXPECT_NE(runs.find("full,,2,2,120,2000,200,1,50,0.1,10,25,120,2000,0.9,c.yaml"), std::string::npos) << runs;
  EXPECT_NE(runs.find("lever,,1,1,100,2000,200,0.4,20,0.2,4,25,,,0.9,lever.yaml"), std::string::npos) << runs;
  const std::string sum = slurp(out / "summary.csv");
  EXPECT_NE(sum.find("full,2,2,final_return,40,"), std::string::npos) << sum;
  EXPECT_NE(sum.find("full,2,2,time_to_threshold_s,90,"), std::string::npos) << sum;
  EXPECT_NE(sum.find("no-credit,2,0,time_to_threshold_s,,,0"), std::string::npos) << sum;
  // Time to 80%: full 90 s, no-dual-pool 120 s -> 25% saved; return 40 against 20 -> +100%.
  const std::string fig6 = slurp(out / "fig6.csv");
  EXPECT_NE(fig6.find("training time saved by the dual pool,25.71,25,90,120"), std::string::npos) << fig6;
  EXPECT_NE(fig6.find("reward gained by the dual pool,64.71,100,40,20"), std::string::npos) << fig6;
  const std::string md = slurp(out / "ablation.md");
  EXPECT_NE(md.find("| no-credit | 2 |"), std::string::npos) << md;
  EXPECT_NE(md.find("| lever | 1 | 40% (n=1) | 90% (n=1) |"), std::string::npos) << md;
  EXPECT_NE(md.find("`lever` from `"), std::string::npos) << md;
  EXPECT_NE(sum.find("full,2,2,final_uav_done,0.9,"), std::string::npos) << sum;
  EXPECT_NE(md.find("| 0/2 | - | - |"), std::string::npos) << md;
  EXPECT_NE(md.find("25.0% (1.5 against 2.0 min)"), std::string::npos) << md;
  // Throughput: decisions 1500 (full), 2500 (no-dual-pool), 2000 (no-credit).
  EXPECT_NE(md.find("## Throughput within the budget"), std::string::npos) << md;
  EXPECT_NE(md.find("| +66.7% | +66.7% |"), std::string::npos) << md;
  EXPECT_NE(md.find("| +33.3% | +33.3% |"), std::string::npos) << md;
  EXPECT_NE(md.find("| +0.0% | +0.0% |"), std::string::npos) << md;
}

TEST(Experiment, PlanErrorsNameWhatIsWrong) {
  AblationPlan p;
  p.config = "/nonexistent.yaml";
  EXPECT_THROW(validate_plan(p), UserError);
  const fs::path d = fs::temp_directory_path() / "coadm_experiment_plan";
  fs::create_directories(d);
  std::ofstream(d / "c.yaml") << "gamma: 0.99\n";
  p.config = (d / "c.yaml").string();
  p.parts = {"credit", "bogus"};
  try {
    validate_plan(p);
    FAIL() << "no error";
  } catch (const UserError& e) {
    EXPECT_NE(std::string(e.what()).find("bogus"), std::string::npos) << e.what();
  }
  p.parts = {"credit"};
  p.seeds = 0;
  EXPECT_THROW(validate_plan(p), UserError);
  p.seeds = 2;
  EXPECT_NO_THROW(validate_plan(p));
  const auto runs = plan_runs(p);
  ASSERT_EQ(runs.size(), 4u);
  EXPECT_EQ(runs[0].arm, "full");
  // Seed by seed: every arm's seed 1 before any arm's seed 2.
  EXPECT_EQ(runs[1].arm, "no-credit");
  EXPECT_EQ(runs[1].seed, 1);
  EXPECT_EQ(runs[2].arm, "full");
  EXPECT_EQ(runs[2].seed, 2);
  EXPECT_EQ(runs[3].arm, "no-credit");
  EXPECT_EQ(runs[3].ablated, "credit");
  EXPECT_EQ(runs[3].seed, 2);
  EXPECT_EQ(runs[3].config, p.config);
  // Lever arms: their own config, the same seeds; names that would clash
  // with another arm's directory, odd names and missing files are refused.
  std::ofstream(d / "lever.yaml") << "gamma: 0.95\n";
  p.levers = {parse_lever_arm("nstep5=" + (d / "lever.yaml").string())};
  EXPECT_NO_THROW(validate_plan(p));
  const auto with_lever = plan_runs(p);
  ASSERT_EQ(with_lever.size(), 6u);
  EXPECT_EQ(with_lever[2].arm, "nstep5");
  EXPECT_EQ(with_lever[2].seed, 1);
  EXPECT_EQ(with_lever[5].arm, "nstep5");
  EXPECT_EQ(with_lever[5].ablated, "");
  EXPECT_EQ(with_lever[5].config, (d / "lever.yaml").string());
  EXPECT_EQ(with_lever[5].dir, (fs::path(p.out) / "nstep5" / "seed-2").string());
  auto refusal = [&](const std::string& arm) -> std::string {
    AblationPlan q = p;
    try {
      q.levers = {parse_lever_arm(arm)};
      validate_plan(q);
    } catch (const UserError& e) {
      return e.what();
    }
    return "";
  };
  EXPECT_NE(refusal("no-credit=" + (d / "lever.yaml").string()).find("taken"), std::string::npos);
  EXPECT_NE(refusal("full=" + (d / "lever.yaml").string()).find("taken"), std::string::npos);
  EXPECT_NE(refusal("../x=" + (d / "lever.yaml").string()).find("name"), std::string::npos);
  EXPECT_NE(refusal("x=/nonexistent.yaml").find("no training YAML"), std::string::npos);
  EXPECT_NE(refusal("nstep5").find("NAME=CONFIG"), std::string::npos);
  // Lever arms alone (no ablation) are a plan; nothing at all is not.
  p.parts.clear();
  EXPECT_NO_THROW(validate_plan(p));
  p.levers.clear();
  EXPECT_THROW(validate_plan(p), UserError);
}

}  // namespace coadm::eval
