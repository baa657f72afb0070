#include "eval/evaluation.hpp"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "core/error.hpp"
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

TEST(Evaluation, ForeignCsvIsNotOverwritten) {
  const EvalSpec s = small_spec("coadm_eval_foreign");
  fs::create_directories(s.out);
  std::ofstream(fs::path(s.out) / "episodes.csv") << "a,b,c\n1,2,3\n";
  EXPECT_THROW(run_evaluation(s), UserError);
  EXPECT_EQ(read(fs::path(s.out) / "episodes.csv"), "a,b,c\n1,2,3\n");
}

}  // namespace coadm::eval
