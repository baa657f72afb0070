#include "sim/fixedwing.hpp"

#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>

namespace coadm::sim {

namespace {
constexpr double kDt = 0.01;
FixedWingState cruise(double v) { return FixedWingState{Eigen::Vector3d(0, 0, 50), v, 0, 0, 0}; }
}  // namespace

TEST(FixedWing, TurnRadiusMatchesCoordinatedTurn) {
  FixedWingParams p;
  const PhysicsFlags f;
  const double v = 7.5, bank = 15.0 * kDegToRad;  // rate g tan(15)/7.5 = 20 deg/s < 25
  FixedWingState s = cruise(v);
  s.bank = bank;
  const FixedWingCommand cmd = clamp_command(p, s, {v, bank, 0});
  ASSERT_NEAR(cmd.bank, bank, 1e-12);
  // Fit a circle through the track after settling: centre by averaging.
  std::vector<Eigen::Vector2d> pts;
  for (int k = 0; k < 3000; ++k) {
    fixedwing_step(p, f, s, cmd, kDt);
    if (k >= 500) pts.emplace_back(s.pos.x(), s.pos.y());
  }
  // Least-squares circle (Kasa fit): x^2 + y^2 = a x + b y + c.
  Eigen::MatrixXd A(static_cast<Eigen::Index>(pts.size()), 3);
  Eigen::VectorXd rhs(static_cast<Eigen::Index>(pts.size()));
  for (size_t k = 0; k < pts.size(); ++k) {
    const auto r = static_cast<Eigen::Index>(k);
    A.row(r) << pts[k].x(), pts[k].y(), 1.0;
    rhs(r) = pts[k].squaredNorm();
  }
  const Eigen::Vector3d sol = A.colPivHouseholderQr().solve(rhs);
  const double rmean = std::sqrt(sol(2) + 0.25 * (sol(0) * sol(0) + sol(1) * sol(1)));
  const double expected = v * v / (kGravity * std::tan(bank));
  EXPECT_NEAR(rmean, expected, 1e-3 * expected);
  EXPECT_NEAR(s.airspeed, v, 1e-3);
  EXPECT_NEAR(s.pos.z(), 50.0, 1e-6);
}

TEST(FixedWing, TurnRateNeverExceedsLimit) {
  FixedWingParams p;
  const PhysicsFlags f;
  FixedWingState s = cruise(p.min_speed_mps);
  double top = 0;
  for (int k = 0; k < 2000; ++k) {
    const FixedWingCommand cmd = clamp_command(p, s, {0.0, 10.0, 0.0});  // max bank, min speed
    const double before = s.heading;
    fixedwing_step(p, f, s, cmd, kDt);
    top = std::max(top, std::abs(std::remainder(s.heading - before, 2 * M_PI)) / kDt);
  }
  EXPECT_LE(top, p.max_turn_rate_rps * (1 + 1e-9));
  EXPECT_GT(top, 0.95 * p.max_turn_rate_rps);
}

TEST(FixedWing, CannotFlyBelowMinimumAirspeedOrAboveMax) {
  FixedWingParams p;
  const PhysicsFlags f;
  FixedWingState s = cruise(p.max_speed_mps);
  double lo = 1e9, hi = 0;
  // Ask to stop while climbing as hard as possible, then to dive fast.
  for (int k = 0; k < 3000; ++k) {
    fixedwing_step(p, f, s, clamp_command(p, s, {0.0, 0.0, 1.0}), kDt);
    lo = std::min(lo, s.airspeed);
  }
  EXPECT_GE(lo, p.min_speed_mps - 1e-9);
  EXPECT_NEAR(s.airspeed, p.min_speed_mps, 0.01);
  EXPECT_GT(s.gamma, 0.0);  // still climbing: the climb limit holds at min speed
  for (int k = 0; k < 3000; ++k) {
    fixedwing_step(p, f, s, clamp_command(p, s, {100.0, 0.0, -1.0}), kDt);
    hi = std::max(hi, s.airspeed);
  }
  EXPECT_LE(hi, p.max_speed_mps + 1e-6);
  EXPECT_NEAR(s.gamma, -p.max_descent_angle_rad, 1e-3);
}

TEST(FixedWing, CommandsAreClampedIntoTheEnvelope) {
  FixedWingParams p;
  const FixedWingState s = cruise(7.0);
  const FixedWingCommand c = clamp_command(p, s, {0.5, 2.0, -2.0});
  EXPECT_EQ(c.airspeed, p.min_speed_mps);
  EXPECT_NEAR(kGravity * std::tan(c.bank) / p.min_speed_mps, p.max_turn_rate_rps, 1e-9);
  EXPECT_EQ(c.gamma, -p.max_descent_angle_rad);
}

}  // namespace coadm::sim
