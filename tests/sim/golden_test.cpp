// Golden files: the recorded reference flights of tests/data/golden_*.csv
// (made by tests/data/make_golden.sh) replayed step by step. A change of
// dynamics, controller, sensing or the reference controller shows up here.
#include <gtest/gtest.h>

#include <fstream>
#include <sstream>

#include "sim/scripted.hpp"
#include "sim/trajectory.hpp"

namespace coadm::sim {

namespace {

std::vector<std::vector<double>> read_csv(const std::string& path) {
  std::ifstream in(path);
  EXPECT_TRUE(in.good()) << path;
  std::string line;
  std::getline(in, line);  // header
  std::vector<std::vector<double>> rows;
  while (std::getline(in, line)) {
    std::vector<double> r;
    std::stringstream ss(line);
    std::string cell;
    while (std::getline(ss, cell, ',')) r.push_back(std::stod(cell));
    rows.push_back(r);
  }
  return rows;
}

void replay(const std::string& airframe) {
  const std::string dir = COADM_SOURCE_DIR "/tests/data/";
  const auto rows = read_csv(dir + "golden_" + airframe + ".csv");
  ASSERT_GT(rows.size(), 100u);
  const WorldConfig c = load_world_config(
      dir + "golden_world.yaml", airframe_preset(airframe_type_from_string(airframe)));
  World w(c, 3);
  TrajectoryRecorder rec;
  w.set_observer(&rec);
  w.reset(3);  // what `coadm sim --seed 3` flies as episode 0
  PotentialFieldPolicy pol;
  std::vector<float> acts(static_cast<size_t>(w.n_uav()) * 4);
  while (!w.episode_over()) {
    for (int i = 0; i < w.n_uav(); ++i) {
      pol.act(w.observation(i), {}, std::span<float>(&acts[4 * static_cast<size_t>(i)], 4));
    }
    w.step(acts);
  }
  const Trajectory t = rec.trajectory(w);
  ASSERT_EQ(t.n_frames() * static_cast<size_t>(t.n_uav), rows.size());
  double worst = 0;
  for (size_t k = 0; k < t.n_frames(); ++k) {
    for (int i = 0; i < t.n_uav; ++i) {
      const auto& r = rows[k * static_cast<size_t>(t.n_uav) + static_cast<size_t>(i)];
      ASSERT_EQ(static_cast<int>(r[1]), i);
      EXPECT_NEAR(r[0], t.time[k], 1e-12);
      const double* u = t.uav(k, i);
      for (int j = 0; j < 12; ++j) worst = std::max(worst, std::abs(u[j] - r[2 + static_cast<size_t>(j)]));
      EXPECT_EQ(static_cast<int>(r[2 + 16]), static_cast<int>(u[16])) << "status, frame " << k;
    }
  }
  // Same compiler and flags replay bit for bit; the tolerance allows other
  // floating-point contraction choices, far below any behavioural change.
  EXPECT_LT(worst, 1e-6) << airframe;
}

}  // namespace

TEST(Golden, MultirotorForestFlightReplays) { replay("multirotor"); }
TEST(Golden, FixedWingForestFlightReplays) { replay("fixedwing"); }

}  // namespace coadm::sim
