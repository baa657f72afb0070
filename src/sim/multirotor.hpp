// Multi-rotor: 6-DoF rigid body with four rotors in an X layout.
//
// State x = (p, v, q, w_body, W):   p, v world ENU [m, m/s]; q body(FLU)->world
// unit quaternion; w_body body rates [rad/s]; W the four rotor speeds [rad/s].
// Forces: rotor thrust kf W_i^2 along body z, gravity, quadratic drag
// F_d = -1/2 rho Cd A(v) |v| v with A(v) the frame's projected area normal to
// the body-frame velocity. Torques: rotor arms and yaw reaction km W_i^2.
// Motor lag: dW/dt = (W_cmd - W) / tau_m. Integrated with RK4 (zero-order
// hold on W_cmd).
//
// Rotor layout (body FLU, viewed from above): 0 front-left (CCW), 1 rear-left
// (CW), 2 rear-right (CCW), 3 front-right (CW); CCW rotors produce a -z
// reaction torque.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "sim/airframe.hpp"

namespace coadm::sim {

struct MultirotorState {
  Eigen::Vector3d pos = Eigen::Vector3d::Zero();        // [m] world
  Eigen::Vector3d vel = Eigen::Vector3d::Zero();        // [m/s] world
  Eigen::Quaterniond att = Eigen::Quaterniond::Identity();  // body -> world
  Eigen::Vector3d omega = Eigen::Vector3d::Zero();      // [rad/s] body
  Eigen::Vector4d rotor = Eigen::Vector4d::Zero();      // [rad/s]
};

// Integrator and setpoint memory of the cascaded controller.
struct MultirotorControllerState {
  double yaw_setpoint = 0.0;                          // [rad]
  Eigen::Vector3d vel_integral = Eigen::Vector3d::Zero();  // [m/s * s]
};

// Velocity + yaw-rate command, already inside the feasible envelope.
struct MultirotorCommand {
  Eigen::Vector3d vel_world = Eigen::Vector3d::Zero();  // [m/s]
  double yaw_rate = 0.0;                                // [rad/s]
};

// Precomputed quantities of a parameter set (mixer inverse, inverse inertia).
struct MultirotorModel {
  explicit MultirotorModel(const MultirotorParams& p, const PhysicsFlags& flags = {});
  MultirotorParams p;
  PhysicsFlags flags;
  Eigen::Matrix4d mix;      // [T, tx, ty, tz] = mix * f (rotor thrusts)
  Eigen::Matrix4d mix_inv;  // f = mix_inv * [T, tx, ty, tz]
  Eigen::Vector3d inv_inertia;
  Eigen::Vector3d area;     // projected areas normal to body x, y, z [m^2]
  double max_horizontal_acc;  // g tan(max tilt) [m/s^2]
};

// Time derivative of the state for rotor-speed commands rotor_cmd.
struct MultirotorDeriv {
  Eigen::Vector3d dpos, dvel;
  Eigen::Vector4d dq;  // (w, x, y, z)
  Eigen::Vector3d domega;
  Eigen::Vector4d drotor;
};
MultirotorDeriv multirotor_deriv(const MultirotorModel& m, const MultirotorState& s,
                                 const Eigen::Vector4d& rotor_cmd);

// Drag force on the airframe at world velocity v and attitude q [N].
Eigen::Vector3d multirotor_drag(const MultirotorModel& m, const Eigen::Quaterniond& q,
                                const Eigen::Vector3d& vel_world);

// One RK4 step of length dt [s]; the quaternion is renormalized.
void multirotor_step(const MultirotorModel& m, MultirotorState& s, const Eigen::Vector4d& rotor_cmd,
                     double dt);

// Clamps a raw command into the envelope: horizontal+vertical speed limited
// to max speed (vertical also to max climb rate), yaw rate to its limit.
MultirotorCommand clamp_command(const MultirotorParams& p, const Eigen::Vector3d& vel,
                                double yaw_rate);

// Cascaded controller (velocity -> attitude -> body rate -> mixer), run once
// per simulation step: returns rotor-speed commands [rad/s].
Eigen::Vector4d multirotor_control(const MultirotorModel& m, const MultirotorState& s,
                                   const MultirotorCommand& cmd, MultirotorControllerState& c,
                                   double dt);

// A state hovering at pos with rotors at hover speed.
MultirotorState multirotor_hover_state(const MultirotorModel& m, const Eigen::Vector3d& pos,
                                       double yaw);

// Roll, pitch, yaw (ZYX Euler) of a body->world quaternion [rad].
Eigen::Vector3d quat_to_rpy(const Eigen::Quaterniond& q);

}  // namespace coadm::sim
