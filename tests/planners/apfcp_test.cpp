#include "planners/apfcp.hpp"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "core/error.hpp"
#include "planner_test_util.hpp"

namespace coadm::planners {

using namespace coadm::planners::testing;

TEST(Apfcp, ReachesGoalInOpenFieldBothAirframes) {
  for (auto a : {sim::AirframeType::kMultirotor, sim::AirframeType::kFixedWing}) {
    ApfcpPolicy p;
    expect_all_reach_goal(fly(open_world(a), p), std::string("open ") + sim::to_string(a));
  }
}

TEST(Apfcp, AvoidsSingleObstacleOnTheStraightLine) {
  for (auto a : {sim::AirframeType::kMultirotor, sim::AirframeType::kFixedWing}) {
    ApfcpPolicy p;
    const Outcome o = fly(single_obstacle_world(a), p);
    expect_all_reach_goal(o, std::string("single obstacle ") + sim::to_string(a));
    EXPECT_GT(o.min_obstacle_clearance, 0.0);
  }
}

namespace {
// Formation error: RMSE of p_i - (centre + d_i), centre = mean(p_j - d_j).
double formation_rmse(const sim::World& w) {
  Eigen::Vector3d c = Eigen::Vector3d::Zero();
  for (int i = 0; i < 7; ++i) c += w.state().pos[i] - w.offsets()[i];
  c /= 7;
  double e2 = 0;
  for (int i = 0; i < 7; ++i) e2 += (w.state().pos[i] - c - w.offsets()[i]).squaredNorm();
  return std::sqrt(e2 / 7);
}
double rmse_after(double consensus_gain, double seconds, double* start_rmse) {
  sim::WorldConfig c = open_world(sim::AirframeType::kMultirotor);
  c.episode.start_jitter_m = 1.1;  // perturbed start, up to 1.1 m from the slots
  c.scenario.length_m = 200;
  sim::World w(c, 5);
  w.reset(5);
  ApfcpParams prm;
  prm.consensus_gain = consensus_gain;
  ApfcpPolicy p(prm);
  *start_rmse = formation_rmse(w);
  sim::rollout(w, p, static_cast<int64_t>(seconds / 0.1));
  return formation_rmse(w);
}
}  // namespace

TEST(Apfcp, ConsensusRestoresFormationAfterPerturbation) {
  double start = 0, start0 = 0;
  const double with = rmse_after(0.4, 15.0, &start);
  const double without = rmse_after(0.0, 15.0, &start0);
  EXPECT_EQ(start, start0);  // same perturbed start
  EXPECT_GT(start, 0.4);
  EXPECT_LT(with, 0.25 * start);  // consensus pulls the slots back
  EXPECT_GT(without, 0.6 * start);  // without it the error stays
}

TEST(Apfcp, ParamsFileErrorsNameKeyAndValue) {
  const auto f = std::filesystem::temp_directory_path() / "coadm_apfcp_bad.yaml";
  std::ofstream(f) << "consensus_gain: -1\n";
  try {
    make_apfcp(f.string());
    FAIL();
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("key 'consensus_gain' = '-1'"), std::string::npos) << e.what();
  }
  EXPECT_NO_THROW(make_apfcp(COADM_SOURCE_DIR "/configs/planners/apfcp.yaml"));
}

}  // namespace coadm::planners
