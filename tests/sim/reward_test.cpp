#include "sim/reward.hpp"

#include <gtest/gtest.h>

namespace coadm::sim {

TEST(Reward, SpeedTermPeaksAtDesiredSpeed) {
  EXPECT_DOUBLE_EQ(speed_reward(3.0, 3.0, 3.3), 1.0);
  EXPECT_LT(speed_reward(1.0, 3.0, 3.3), speed_reward(2.5, 3.0, 3.3));
  EXPECT_NEAR(speed_reward(0.0, 3.3, 3.3), std::exp(-1.0), 1e-12);
}

TEST(Reward, AngularTermPenalizesRate) {
  EXPECT_DOUBLE_EQ(angular_reward(0, 0), 1.0);
  EXPECT_DOUBLE_EQ(angular_reward(180, 0), 0.5);
  EXPECT_DOUBLE_EQ(angular_reward(720, 0), 0.0);
}

TEST(Reward, PotentialFieldAndObstacleTerm) {
  const Eigen::Vector3d p(0, 0, 0), goal(10, 0, 0);
  const Eigen::Vector3d fa = attraction_force(p, goal, 1.0);
  EXPECT_NEAR(fa.norm(), 1.0, 1e-12);  // bounded
  EXPECT_EQ(repulsion_force(5.0, Eigen::Vector3d::UnitY(), 1.0, 4.0, 1.0), Eigen::Vector3d::Zero());
  const Eigen::Vector3d fr = repulsion_force(1.0, Eigen::Vector3d::UnitY(), 1.0, 4.0, 1.0);
  EXPECT_NEAR(fr.y(), (1.0 - 0.25), 1e-12);
  // Flying along the force, clear of obstacles: +1; against it: -1.
  EXPECT_DOUBLE_EQ(obstacle_reward(Eigen::Vector3d(2, 0, 0), fa, 10.0, 1.0), 1.0);
  EXPECT_DOUBLE_EQ(obstacle_reward(Eigen::Vector3d(-2, 0, 0), fa, 10.0, 1.0), -1.0);
  // Inside the safe distance c0 the term drops linearly.
  EXPECT_DOUBLE_EQ(obstacle_reward(Eigen::Vector3d(2, 0, 0), fa, 0.5, 1.0), 0.5);
}

}  // namespace coadm::sim
