#include "sim/trajectory.hpp"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "core/error.hpp"
#include "sim/scripted.hpp"

namespace coadm::sim {

namespace fs = std::filesystem;

namespace {
Trajectory record_episode(uint64_t seed) {
  WorldConfig c = default_world_config(AirframeType::kMultirotor, ScenarioType::kForest);
  c.scenario.obstacles = 10;
  c.episode.time_limit_s = 8;
  World w(c, seed);
  TrajectoryRecorder rec;
  w.set_observer(&rec);
  w.reset(seed);
  PotentialFieldPolicy pol;
  std::vector<float> acts(28);
  while (!w.episode_over()) {
    for (int i = 0; i < 7; ++i) pol.act(w.observation(i), {}, std::span<float>(&acts[4 * i], 4));
    w.step(acts);
  }
  return rec.trajectory(w);
}
}  // namespace

TEST(Trajectory, RoundTripsExactly) {
  const Trajectory t = record_episode(9);
  EXPECT_EQ(t.n_frames(), 81u);  // t = 0 and every 0.1 s up to 8 s
  const fs::path p = fs::temp_directory_path() / "coadm_traj_test.ctraj";
  write_trajectory(p.string(), t);
  const Trajectory r = read_trajectory(p.string());
  EXPECT_EQ(r.n_uav, 7);
  EXPECT_EQ(r.time, t.time);
  EXPECT_EQ(r.data, t.data);
  EXPECT_EQ(r.header["scenario"]["obstacles"].size(), 12u);  // 10 trees, the two geofence walls
  EXPECT_EQ(r.header["scenario"]["seed"].get<uint64_t>(), 9u);
  EXPECT_EQ(r.header["result"], t.header["result"]);
  EXPECT_EQ(r.header["n_frames"].get<size_t>(), t.n_frames());
  EXPECT_EQ(r.header["uav_fields"].size(), static_cast<size_t>(kTrajUavFields));
  // Timed out at 8 s: UAVs still flying carry the cause "timeout".
  const auto& res = r.header["result"];
  ASSERT_EQ(res["end"], "timeout");
  int flying = 0, timeout_causes = 0;
  for (int i = 0; i < 7; ++i) {
    flying += r.status(r.n_frames() - 1, i) == 0;
    timeout_causes += res["cause"][static_cast<size_t>(i)] == "timeout";
  }
  EXPECT_GT(flying, 0);
  EXPECT_EQ(res["uavs_timed_out"].get<int>(), flying);
  EXPECT_EQ(timeout_causes, flying);
  // Positions move forward over the episode.
  EXPECT_GT(r.pos(r.n_frames() - 1, 0).x(), r.pos(0, 0).x() + 10);
}

TEST(Trajectory, RejectsCorruptFilesWithClearErrors) {
  const Trajectory t = record_episode(2);
  const fs::path p = fs::temp_directory_path() / "coadm_traj_bad.ctraj";
  write_trajectory(p.string(), t);
  std::string bytes;
  {
    std::ifstream in(p, std::ios::binary);
    bytes.assign(std::istreambuf_iterator<char>(in), {});
  }
  auto expect_error = [&](const std::string& content, const std::string& what) {
    std::ofstream(p, std::ios::binary | std::ios::trunc) << content;
    try {
      read_trajectory(p.string());
      FAIL() << "no error for " << what;
    } catch (const UserError& e) {
      EXPECT_NE(std::string(e.what()).find(what), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find(p.string()), std::string::npos) << e.what();
    }
  };
  expect_error(bytes.substr(0, bytes.size() - 8), "truncated");
  expect_error("NOTATRAJ" + bytes.substr(8), "bad magic");
  std::string v2 = bytes;
  v2[8] = 2;
  expect_error(v2, "format version 2");
  EXPECT_THROW(read_trajectory("/nonexistent.ctraj"), UserError);
}

}  // namespace coadm::sim
