// Airframe parameters: Table 3 of the paper plus every constant the table
// lacks, each with its derivation. Presets are named constants; YAML files
// under configs/airframes/ override any field (see load_airframe).
#pragma once

#include <Eigen/Core>
#include <string>

namespace coadm::sim {

enum class AirframeType { kMultirotor, kFixedWing };
const char* to_string(AirframeType t);
AirframeType airframe_type_from_string(const std::string& s);  // throws UserError

inline constexpr double kGravity = 9.81;     // [m/s^2]
inline constexpr double kAirDensity = 1.225; // [kg/m^3], ISA sea level
inline constexpr double kDegToRad = 0.017453292519943295;

// Switches for each physical effect (gym-pybullet-drones style).
struct PhysicsFlags {
  bool gravity = true;
  bool drag = true;
  bool motor_lag = true;
};

struct MultirotorParams {
  // --- Table 3 ---
  double max_speed_mps = 15.0 / 3.6;          // 15 km/h
  double max_altitude_m = 100.0;
  Eigen::Vector3d size_m{0.35, 0.28, 0.11};   // length x width x height
  double mass_kg = 1.05;
  double drag_coefficient = 0.48;             // Cd
  double max_angular_rate_rps = 200.0 * kDegToRad;  // 200 deg/s, body-rate saturation

  // --- Derived / chosen (not in Table 3) ---
  // Rotor centres in an X layout inset from the frame corners by ~5 cm
  // (motor bell radius + clearance): (+-arm_x, +-arm_y).
  double arm_x_m = 0.125;
  double arm_y_m = 0.100;
  // Inertia of a solid box of the Table 3 size and mass: I = m/12 (b^2 + c^2).
  // Ixx = 1.05/12 (0.28^2 + 0.11^2), Iyy = 1.05/12 (0.35^2 + 0.11^2),
  // Izz = 1.05/12 (0.35^2 + 0.28^2).
  Eigen::Vector3d inertia_kgm2{0.0079188, 0.0117784, 0.0175788};
  // Thrust-to-weight 2:1 at max rotor speed 1000 rad/s (~9500 rpm, typical
  // for 8" props on a 1 kg quad): kf = 2 m g / 4 / w_max^2.
  double max_rotor_speed_rps = 1000.0;
  double thrust_coeff = 2.0 * 1.05 * kGravity / 4.0 / (1000.0 * 1000.0);  // kf [N/(rad/s)^2]
  // Yaw torque per thrust of ~1.6 cm, the usual km/kf of small props.
  double torque_coeff = 0.016 * (2.0 * 1.05 * kGravity / 4.0 / (1000.0 * 1000.0));  // km [N m/(rad/s)^2]
  // First-order motor lag: 20 ms, typical of small BLDC motors with props.
  double motor_time_constant_s = 0.02;
  // Command envelope of the velocity controller.
  double max_climb_rate_mps = 2.0;     // |vz| command limit (about half of max speed)
  double max_yaw_rate_cmd_rps = 90.0 * kDegToRad;
  double max_tilt_rad = 35.0 * kDegToRad;
  // Cascaded controller gains (velocity -> attitude -> rate). The rate loop
  // with the 20 ms motor lag is critically damped (zeta = 1/(2 sqrt(k tau))
  // = 1.02), so body rates do not overshoot their 200 deg/s saturation; the
  // velocity PI has a double pole at -1/s (s^2 + k s + k_i) and a speed
  // governor keeps |v| under max speed (see multirotor_control).
  double k_vel = 2.0;     // [1/s]
  double k_vel_i = 1.0;   // [1/s^2]
  double k_att = 6.0;     // [1/s]
  double k_rate = 12.0;   // [1/s]

  // Collision body: sphere of half the horizontal diagonal.
  double body_radius_m() const { return 0.5 * size_m.head<2>().norm(); }
  double hover_rotor_speed() const;
};

struct FixedWingParams {
  // --- Table 3 ---
  double max_speed_mps = 30.0 / 3.6;  // 30 km/h
  double max_altitude_m = 250.0;
  Eigen::Vector3d size_m{2.43, 1.45, 0.18};  // span x length x height
  double mass_kg = 3.2;
  double drag_coefficient = 0.054;           // Cd, referenced to wing area
  double max_turn_rate_rps = 25.0 * kDegToRad;

  // --- Derived / chosen ---
  // Wing area: span 2.43 m x mean chord 0.33 m.
  double wing_area_m2 = 0.80;
  // Stall speed with a high-lift wing (CLmax 1.8): sqrt(2 m g / (rho S CLmax))
  // = sqrt(2 * 3.2 * 9.81 / (1.225 * 0.8 * 1.8)) = 5.97 m/s; minimum airspeed
  // is set at 6.0 m/s (21.6 km/h), so the usable band is 6.0 .. 8.33 m/s.
  double min_speed_mps = 6.0;
  double max_bank_rad = 35.0 * kDegToRad;
  double max_roll_rate_rps = 60.0 * kDegToRad;
  // Flight-path angle limits: +8 deg climb (excess thrust below), -10 deg descent.
  double max_climb_angle_rad = 8.0 * kDegToRad;
  double max_descent_angle_rad = 10.0 * kDegToRad;
  // Max thrust = drag at max speed + weight * sin(max climb):
  // 0.5 * 1.225 * 8.33^2 * 0.054 * 0.8 + 3.2 * 9.81 * sin(8 deg) = 1.84 + 4.37 N.
  double max_thrust_n = 6.3;
  // Braking (idle prop drag + spoilers) so max speed holds at max descent:
  // m g sin(10 deg) = 5.45 N.
  double max_brake_n = 5.5;
  // First-order lags of the autopilot loops.
  double airspeed_time_constant_s = 1.0;
  double bank_time_constant_s = 0.3;
  double climb_time_constant_s = 0.5;

  // Collision body: sphere of half the span.
  double body_radius_m() const { return 0.5 * size_m.x(); }
  // Bank limit that keeps g tan(phi) / V under the turn-rate limit.
  double bank_limit(double airspeed) const;
};

struct AirframeParams {
  AirframeType type = AirframeType::kMultirotor;
  MultirotorParams multirotor;
  FixedWingParams fixedwing;
  PhysicsFlags physics;

  double max_speed() const;
  double max_altitude() const;
  double body_radius() const;
  double max_angular_rate() const;
};

AirframeParams multirotor_preset();
AirframeParams fixedwing_preset();
AirframeParams airframe_preset(AirframeType t);

// Loads configs/airframes/*.yaml: `type` picks the preset, other keys override.
AirframeParams load_airframe(const std::string& file);

}  // namespace coadm::sim
