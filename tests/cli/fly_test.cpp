// `coadm fly` end to end: a small actor flies the tiny scenario (3 UAVs, one
// onboard module each), the output names every episode, the metrics and the
// decision latency, --out holds the summary and trajectories; an actor that
// reads the predictor's embedding flies on graph frames; actors that do not
// fit the world and bad files are refused with exit code 2 before anything
// is written.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "support/run_coadm.hpp"
#include "core/files.hpp"
#include "core/rng.hpp"
#include "rl/actor_model.hpp"
#include "rl/predict/record.hpp"
#include "sim/config.hpp"
#include "sim/trajectory.hpp"
#include "sim/world.hpp"

namespace fs = std::filesystem;

namespace {

using Result = coadm::testing::CommandResult;
Result run(const std::string& args) { return coadm::testing::run_coadm(args); }

fs::path tmpdir(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("coadm_fly_test_" + name);
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

const std::string kTiny = std::string(COADM_SOURCE_DIR) + "/configs/scenarios/tiny.yaml";

// A small random actor for a world of obs_dim floats.
void write_actor(const fs::path& path, int obs_dim, int agents, const std::string& airframe) {
  coadm::rl::ActorModel m(coadm::rl::ActorShape{obs_dim, agents, 16, 4});
  coadm::Rng rng(3);
  std::vector<float> p(m.shape().parameter_count());
  for (float& x : p) x = static_cast<float>(rng.normal() * 0.1);
  m.set_parameters(p);
  m.airframe = airframe;
  m.save(path);
}

int tiny_obs_dim(const std::string& uav = "multirotor") {
  return coadm::sim::World(coadm::sim::resolve_world_config(uav, kTiny), 1).layout().size;
}

}  // namespace

TEST(CoadmFly, FliesTheTinySwarmWithOneModulePerUav) {
  const fs::path d = tmpdir("ok");
  write_actor(d / "actor.pt", tiny_obs_dim(), 3, "multirotor");
  const fs::path out = d / "out";
  const Result r = run("fly --policy " + (d / "actor.pt").string() + " --scenario " + kTiny +
                       " --episodes 2 --seed 4 --out " + out.string());
  ASSERT_EQ(r.code, 0) << r.output;
  for (const char* s : {"episode 0:", "episode 1:", "3 UAVs", "2 episode(s): success",
                        "completion time CT (Eq. 14)", "VSSIM = 1 - SSIM (Eq. 18)", "onboard decision latency",
                        "p99", "3 module instances"}) {
    EXPECT_NE(r.output.find(s), std::string::npos) << s << " in\n" << r.output;
  }
  std::ifstream in(out / "summary.json");
  const auto s = nlohmann::json::parse(in);
  EXPECT_EQ(s["command"], "fly");
  EXPECT_EQ(s["n_uav"].get<int>(), 3);
  ASSERT_EQ(s["episodes"].size(), 2u);
  EXPECT_EQ(s["episodes"][1]["scenario_seed"].get<uint64_t>(), 5u);
  EXPECT_EQ(s["aggregate"]["episodes"].get<int>(), 2);
  const auto& l = s["decision_latency"];
  EXPECT_GT(l["decisions"].get<int>(), 0);
  EXPECT_GT(l["mean_us"].get<double>(), 0.0);
  EXPECT_GE(l["p99_us"].get<double>(), l["p50_us"].get<double>());
  EXPECT_EQ(s["decision_latency_per_uav"].size(), 3u);
  const auto t = coadm::sim::read_trajectory((out / "episode_0001.ctraj").string());
  EXPECT_EQ(t.n_uav, 3);
  EXPECT_GT(t.n_frames(), 2u);
  EXPECT_EQ(t.header["result"]["end"], s["episodes"][1]["end"]);

  // Deterministic: the same command flies the same episodes.
  const fs::path again = d / "again";
  ASSERT_EQ(run("fly --policy " + (d / "actor.pt").string() + " --scenario " + kTiny +
                " --episodes 2 --seed 4 --out " + again.string())
                .code,
            0);
  EXPECT_EQ(coadm::read_file(out / "episode_0001.ctraj"),
            coadm::read_file(again / "episode_0001.ctraj"));
}

// An actor fed the prediction network's embedding: every UAV builds its own
// graph frames and decides through coadm_onboard_decide_graph.
TEST(CoadmFly, FliesAnActorThatReadsThePredictorsEmbedding) {
  const fs::path d = tmpdir("embedding");
  const coadm::sim::WorldConfig w = coadm::sim::resolve_world_config("multirotor", kTiny);
  coadm::rl::predict::PredictorShape ps = coadm::rl::predict::predictor_shape(w, 4);
  ps.gcn_hidden = ps.lstm_hidden = 8;
  coadm::rl::ActorModel m(coadm::rl::ActorShape{tiny_obs_dim() + 8, 3, 16, 4});
  m.airframe = "multirotor";
  m.predictor = coadm::rl::ActorPredictor{coadm::rl::predict::PredictorModel(ps),
                                          coadm::rl::predict::graph_scale(w), true};
  m.save(d / "actor.pt");
  const Result r = run("fly --policy " + (d / "actor.pt").string() + " --scenario " + kTiny);
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_NE(r.output.find("graph frames + predictor embedding"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("episode 0:"), std::string::npos) << r.output;
}

TEST(CoadmFly, RefusesActorsThatDoNotFitAndBadFiles) {
  const fs::path d = tmpdir("refuse");
  const int obs = tiny_obs_dim();
  write_actor(d / "fw.pt", tiny_obs_dim("fixedwing"), 3, "fixedwing");
  write_actor(d / "wide.pt", obs + 2, 3, "multirotor");
  write_actor(d / "two.pt", obs, 2, "multirotor");
  coadm::write_text_atomic(d / "junk.pt", "not an actor");
  auto refused = [&](const std::string& file, const std::string& what) {
    const fs::path out = d / ("out_" + file);
    const Result r = run("fly --policy " + (d / file).string() + " --scenario " + kTiny +
                         " --out " + out.string());
    EXPECT_EQ(r.code, 2) << file << "\n" << r.output;
    EXPECT_NE(r.output.find(what), std::string::npos) << file << "\n" << r.output;
    EXPECT_FALSE(fs::exists(out)) << file << ": wrote before refusing";
  };
  refused("fw.pt", "trained for the fixedwing, this world flies the multirotor");
  refused("wide.pt", "observations of " + std::to_string(obs + 2) + " floats, this world gives " +
                         std::to_string(obs));
  refused("two.pt", "knows 2 agent ids, this world flies 3 UAVs");
  refused("junk.pt", "junk.pt");
  refused("missing.pt", "missing.pt");
  // The fixed-wing actor flies the fixed-wing world.
  const Result fw =
      run("fly --policy " + (d / "fw.pt").string() + " --uav fixedwing --scenario " + kTiny);
  EXPECT_EQ(fw.code, 0) << fw.output;
}
