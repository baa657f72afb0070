#include "sim/trajectory.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>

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

// A header crafted by hand (fields every reader relies on missing, of the
// wrong type or size, absurd counts) is refused by name at read time, never
// left to a reader to crash on (issue 23: `coadm metrics` segfaulted on an
// empty offset list and on zero frames, and reported internal errors).
TEST(Trajectory, RefusesCraftedHeadersByTheFieldAtFault) {
  const Trajectory t = record_episode(3);
  const fs::path p = fs::temp_directory_path() / "coadm_traj_crafted.ctraj";
  auto refusal = [&](const nlohmann::json& header, size_t frames) -> std::string {
    Trajectory c = t;
    c.header = header;
    c.time.resize(frames);
    c.data.resize(frames * static_cast<size_t>(c.n_uav) * kTrajUavFields);
    write_trajectory(p.string(), c);
    try {
      read_trajectory(p.string());
    } catch (const UserError& e) {
      return e.what();
    }
    return "";
  };
  const size_t all = t.n_frames();
  ASSERT_EQ(refusal(t.header, all), "");  // the untouched header reads
  struct Case {
    const char* what;
    std::function<void(nlohmann::json&)> edit;
  };
  const std::vector<Case> cases = {
      {"formation.offsets", [](nlohmann::json& h) { h["formation"]["offsets"] = nlohmann::json::array(); }},
      {"formation.offsets", [](nlohmann::json& h) { h["formation"]["offsets"][0] = {1, 2}; }},
      {"goals", [](nlohmann::json& h) { h["goals"] = nlohmann::json::array(); }},
      {"result", [](nlohmann::json& h) { h.erase("result"); }},
      {"result.uavs_done", [](nlohmann::json& h) { h["result"]["uavs_done"] = "seven"; }},
      {"result.uavs_crashed", [](nlohmann::json& h) { h["result"]["uavs_crashed"] = 99; }},
      {"result.done_time_s", [](nlohmann::json& h) { h["result"]["done_time_s"] = nlohmann::json::array(); }},
      {"result.end", [](nlohmann::json& h) { h["result"]["end"] = "exploded"; }},
      {"result.crashes", [](nlohmann::json& h) { h["result"]["crashes"]["uav"] = -1; }},
      {"airframe.max_speed_mps", [](nlohmann::json& h) { h["airframe"]["max_speed_mps"] = "fast"; }},
      {"episode.record_dt_s", [](nlohmann::json& h) { h["episode"]["record_dt_s"] = 0; }},
      {"scenario.obstacles", [](nlohmann::json& h) { h["scenario"]["obstacles"] = "x"; }},
      {"scenario.seed", [](nlohmann::json& h) { h["scenario"]["seed"] = -4; }},
  };
  for (const Case& c : cases) {
    nlohmann::json h = t.header;
    c.edit(h);
    const std::string why = refusal(h, all);
    EXPECT_NE(why.find(c.what), std::string::npos) << c.what << ": " << why;
  }
  // Zero frames, and a frame count that would overflow the size computation.
  EXPECT_NE(refusal(t.header, 0).find("n_frames"), std::string::npos);
  {
    write_trajectory(p.string(), t);
    std::string bytes;
    {
      std::ifstream in(p, std::ios::binary);
      bytes.assign(std::istreambuf_iterator<char>(in), {});
    }
    const std::string from = "\"n_frames\":" + std::to_string(all);
    const size_t at = bytes.find(from);
    ASSERT_NE(at, std::string::npos);
    std::string huge = bytes;
    const std::string to = "\"n_frames\":9999999999999999999";  // below 2^64; times the frame size it is not
    huge.replace(at, from.size(), to);
    uint64_t hlen = 0;
    std::memcpy(&hlen, huge.data() + 12, 8);
    hlen += to.size() - from.size();
    std::memcpy(huge.data() + 12, &hlen, 8);
    std::ofstream(p, std::ios::binary | std::ios::trunc) << huge;
    try {
      read_trajectory(p.string());
      FAIL() << "a frame count the file does not hold was read";
    } catch (const UserError& e) {
      EXPECT_NE(std::string(e.what()).find("truncated"), std::string::npos) << e.what();
    }
  }
  // A frame whose status is not one of the three, or whose position is not finite.
  {
    Trajectory c = t;
    c.data[16] = 7;  // frame 0, UAV 0, status
    write_trajectory(p.string(), c);
    EXPECT_THROW(read_trajectory(p.string()), UserError);
    c = t;
    c.data[kTrajUavFields + 1] = std::nan("");  // frame 0, UAV 1, pos.y
    write_trajectory(p.string(), c);
    EXPECT_THROW(read_trajectory(p.string()), UserError);
  }
  fs::remove(p);
}

}  // namespace coadm::sim
