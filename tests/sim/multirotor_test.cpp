#include "sim/multirotor.hpp"

#include <gtest/gtest.h>

#include <cmath>

namespace coadm::sim {

using Eigen::Vector3d;
using Eigen::Vector4d;

namespace {
constexpr double kDt = 0.01;
MultirotorModel model(PhysicsFlags f = {}) { return MultirotorModel(MultirotorParams{}, f); }
}  // namespace

TEST(Multirotor, HoverThrustBalancesGravity) {
  const auto m = model();
  MultirotorState s = multirotor_hover_state(m, Vector3d(0, 0, 10), 0.3);
  const double w = m.p.hover_rotor_speed();
  EXPECT_NEAR(4 * m.p.thrust_coeff * w * w, m.p.mass_kg * kGravity, 1e-9);
  const auto d = multirotor_deriv(m, s, Vector4d::Constant(w));
  EXPECT_NEAR(d.dvel.norm(), 0.0, 1e-12);
  EXPECT_NEAR(d.domega.norm(), 0.0, 1e-12);  // yaw torques cancel
  for (int k = 0; k < 1000; ++k) multirotor_step(m, s, Vector4d::Constant(w), kDt);
  EXPECT_NEAR((s.pos - Vector3d(0, 0, 10)).norm(), 0.0, 1e-9);
  // Slightly less thrust sinks it: the equilibrium is the hover speed, not a bug.
  MultirotorState t = multirotor_hover_state(m, Vector3d(0, 0, 10), 0.0);
  for (int k = 0; k < 100; ++k) multirotor_step(m, t, Vector4d::Constant(0.99 * w), kDt);
  EXPECT_LT(t.pos.z(), 10.0 - 0.05);
}

TEST(Multirotor, FreeFallWithoutDragFollowsHalfGTSquared) {
  PhysicsFlags f;
  f.drag = false;
  const auto m = model(f);
  MultirotorState s;
  s.pos = Vector3d(0, 0, 100);
  const double t = 2.0;
  for (int k = 0; k < static_cast<int>(t / kDt); ++k) multirotor_step(m, s, Vector4d::Zero(), kDt);
  EXPECT_NEAR(s.pos.z(), 100 - 0.5 * kGravity * t * t, 1e-9);
  EXPECT_NEAR(s.vel.z(), -kGravity * t, 1e-9);
}

TEST(Multirotor, TerminalVelocityMatchesClosedForm) {
  const auto m = model();
  MultirotorState s;
  s.pos = Vector3d(0, 0, 5000);
  for (int k = 0; k < 3000; ++k) multirotor_step(m, s, Vector4d::Zero(), kDt);  // 30 s
  // Falling flat: area normal to body z; v_t = sqrt(2 m g / (rho Cd A)).
  const MultirotorParams& p = m.p;
  const double area = p.size_m.x() * p.size_m.y();
  const double vt = std::sqrt(2 * p.mass_kg * kGravity / (kAirDensity * p.drag_coefficient * area));
  EXPECT_NEAR(-s.vel.z(), vt, 1e-3 * vt);
  EXPECT_GT(vt, 15.0);  // sanity: about 18.9 m/s for Table 3 values
}

TEST(Multirotor, DragOpposesVelocityAndScalesQuadratically) {
  const auto m = model();
  const Eigen::Quaterniond q = Eigen::Quaterniond::Identity();
  const Vector3d f1 = multirotor_drag(m, q, Vector3d(2, 0, 0));
  const Vector3d f2 = multirotor_drag(m, q, Vector3d(4, 0, 0));
  EXPECT_LT(f1.x(), 0);
  EXPECT_NEAR(f2.x() / f1.x(), 4.0, 1e-12);
  EXPECT_NEAR(f1.y(), 0, 1e-15);
}

TEST(Multirotor, VelocityControllerReachesAndHoldsCommand) {
  const auto m = model();
  MultirotorState s = multirotor_hover_state(m, Vector3d(0, 0, 20), 0.0);
  MultirotorControllerState c{0.0, Vector3d::Zero()};
  const MultirotorCommand cmd = clamp_command(m.p, Vector3d(3.0, -1.5, 0.5), 0.0);
  double max_err_late = 0;
  for (int k = 0; k < 1500; ++k) {
    const Vector4d w = multirotor_control(m, s, cmd, c, kDt);
    multirotor_step(m, s, w, kDt);
    if (k > 1000) max_err_late = std::max(max_err_late, (s.vel - cmd.vel_world).norm());
  }
  EXPECT_LT(max_err_late, 0.02);  // holds within 2 cm/s after 10 s
}

TEST(Multirotor, NeverExceedsMaxSpeedOrAngularRate) {
  const auto m = model();
  const double vmax = m.p.max_speed_mps, wmax = m.p.max_angular_rate_rps;
  MultirotorState s = multirotor_hover_state(m, Vector3d(0, 0, 50), 0.0);
  MultirotorControllerState c{0.0, Vector3d::Zero()};
  double top_speed = 0, top_rate = 0;
  // Aggressive reversals at full command plus full yaw rate.
  const Vector3d cmds[] = {{100, 0, 0}, {-100, 0, 0}, {0, 100, 10}, {70, -70, -10}, {0, 0, 0}};
  for (const Vector3d& raw : cmds) {
    const MultirotorCommand cmd = clamp_command(m.p, raw, 10.0);
    EXPECT_LE(cmd.vel_world.norm(), vmax + 1e-12);
    for (int k = 0; k < 400; ++k) {
      const Vector4d w = multirotor_control(m, s, cmd, c, kDt);
      multirotor_step(m, s, w, kDt);
      top_speed = std::max(top_speed, s.vel.norm());
      top_rate = std::max(top_rate, s.omega.cwiseAbs().maxCoeff());
    }
  }
  EXPECT_LE(top_speed, vmax);
  EXPECT_LE(top_rate, wmax);
  EXPECT_GT(top_speed, 0.95 * vmax);  // it does get close: the limit is active
}

TEST(Multirotor, YawRateCommandTurnsTheAirframe) {
  const auto m = model();
  MultirotorState s = multirotor_hover_state(m, Vector3d(0, 0, 20), 0.0);
  MultirotorControllerState c{0.0, Vector3d::Zero()};
  const MultirotorCommand cmd = clamp_command(m.p, Vector3d::Zero(), 0.5);
  for (int k = 0; k < 200; ++k) multirotor_step(m, s, multirotor_control(m, s, cmd, c, kDt), kDt);
  EXPECT_NEAR(quat_to_rpy(s.att).z(), 1.0, 0.1);  // 0.5 rad/s for 2 s, minus lag
  EXPECT_NEAR(s.pos.z(), 20.0, 0.05);
}

}  // namespace coadm::sim

namespace coadm::sim {

TEST(Multirotor, MixerGivesUpYawBeforeThrust) {
  // Full yaw-rate command while hovering: yaw torque saturates the rotors,
  // but thrust and attitude have priority, so the altitude holds.
  const MultirotorModel m{MultirotorParams{}};
  MultirotorState s = multirotor_hover_state(m, Eigen::Vector3d(0, 0, 20), 0.0);
  MultirotorControllerState c{0.0, Eigen::Vector3d::Zero()};
  const MultirotorCommand cmd = clamp_command(m.p, Eigen::Vector3d(4, 0, 0), 100.0);
  double worst = 0;
  for (int k = 0; k < 1000; ++k) {
    multirotor_step(m, s, multirotor_control(m, s, cmd, c, 0.01), 0.01);
    worst = std::max(worst, std::abs(s.pos.z() - 20.0));
  }
  EXPECT_LT(worst, 0.3);
  EXPECT_GT(std::abs(s.omega.z()), 0.5 * m.p.max_yaw_rate_cmd_rps);  // and it does yaw
}

}  // namespace coadm::sim
