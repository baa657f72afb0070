#include "sim/airframe.hpp"

#include <cmath>

#include "core/error.hpp"
#include "core/yaml.hpp"

namespace coadm::sim {

const char* to_string(AirframeType t) {
  return t == AirframeType::kMultirotor ? "multirotor" : "fixedwing";
}

AirframeType airframe_type_from_string(const std::string& s) {
  if (s == "multirotor") return AirframeType::kMultirotor;
  if (s == "fixedwing") return AirframeType::kFixedWing;
  throw UserError("unknown airframe '" + s + "' (expected multirotor or fixedwing)");
}

double MultirotorParams::hover_rotor_speed() const {
  return std::sqrt(mass_kg * kGravity / (4.0 * thrust_coeff));
}

double FixedWingParams::bank_limit(double airspeed) const {
  return std::min(max_bank_rad, std::atan(max_turn_rate_rps * airspeed / kGravity));
}

double AirframeParams::max_speed() const {
  return type == AirframeType::kMultirotor ? multirotor.max_speed_mps : fixedwing.max_speed_mps;
}
double AirframeParams::max_altitude() const {
  return type == AirframeType::kMultirotor ? multirotor.max_altitude_m : fixedwing.max_altitude_m;
}
double AirframeParams::body_radius() const {
  return type == AirframeType::kMultirotor ? multirotor.body_radius_m()
                                           : fixedwing.body_radius_m();
}
double AirframeParams::max_angular_rate() const {
  return type == AirframeType::kMultirotor ? multirotor.max_angular_rate_rps
                                           : fixedwing.max_turn_rate_rps;
}

AirframeParams multirotor_preset() {
  AirframeParams p;
  p.type = AirframeType::kMultirotor;
  return p;
}

AirframeParams fixedwing_preset() {
  AirframeParams p;
  p.type = AirframeType::kFixedWing;
  return p;
}

AirframeParams airframe_preset(AirframeType t) {
  return t == AirframeType::kMultirotor ? multirotor_preset() : fixedwing_preset();
}

namespace {

void read_vec3(YamlMap& m, const std::string& key, Eigen::Vector3d& v, bool positive) {
  if (!m.has(key)) return;
  std::array<double, 3> a{};
  m.get(key, a);
  for (double x : a) {
    if (positive && !(x > 0)) m.fail(key, "every component must be positive");
  }
  v = {a[0], a[1], a[2]};
}

void read_multirotor(YamlMap& m, MultirotorParams& p) {
  double kmh = p.max_speed_mps * 3.6;
  m.get("max_speed_kmh", kmh, Positive{2000.0});
  p.max_speed_mps = kmh / 3.6;
  m.get("max_altitude_m", p.max_altitude_m, Positive{20000.0});
  read_vec3(m, "size_m", p.size_m, true);
  m.get("mass_kg", p.mass_kg, Positive{10000.0});
  m.get("drag_coefficient", p.drag_coefficient, NonNegative{});
  double rate_deg = p.max_angular_rate_rps / kDegToRad;
  m.get("max_angular_rate_dps", rate_deg, Positive{});
  p.max_angular_rate_rps = rate_deg * kDegToRad;
  m.get("arm_x_m", p.arm_x_m, Positive{});
  m.get("arm_y_m", p.arm_y_m, Positive{});
  read_vec3(m, "inertia_kgm2", p.inertia_kgm2, true);
  m.get("max_rotor_speed_rps", p.max_rotor_speed_rps, Positive{});
  m.get("thrust_coeff", p.thrust_coeff, Positive{});
  m.get("torque_coeff", p.torque_coeff, Positive{});
  m.get("motor_time_constant_s", p.motor_time_constant_s, Positive{});
  m.get("max_climb_rate_mps", p.max_climb_rate_mps, Positive{});
  double yaw_deg = p.max_yaw_rate_cmd_rps / kDegToRad;
  m.get("max_yaw_rate_cmd_dps", yaw_deg, Positive{});
  p.max_yaw_rate_cmd_rps = yaw_deg * kDegToRad;
  double tilt_deg = p.max_tilt_rad / kDegToRad;
  m.get("max_tilt_deg", tilt_deg, Range{1.0, 80.0});
  p.max_tilt_rad = tilt_deg * kDegToRad;
  m.get("k_vel", p.k_vel, Positive{});
  m.get("k_vel_i", p.k_vel_i, NonNegative{});
  m.get("k_att", p.k_att, Positive{});
  m.get("k_rate", p.k_rate, Positive{});
  // The rotors together must be able to lift the airframe.
  const double max_thrust = 4.0 * p.thrust_coeff * p.max_rotor_speed_rps * p.max_rotor_speed_rps;
  if (max_thrust <= p.mass_kg * kGravity * 1.05) {
    m.fail("thrust_coeff", "max thrust of the four rotors (" + std::to_string(max_thrust) +
                               " N) cannot lift mass_kg with margin");
  }
}

void read_fixedwing(YamlMap& m, FixedWingParams& p) {
  double kmh = p.max_speed_mps * 3.6;
  m.get("max_speed_kmh", kmh, Positive{2000.0});
  p.max_speed_mps = kmh / 3.6;
  m.get("max_altitude_m", p.max_altitude_m, Positive{20000.0});
  read_vec3(m, "size_m", p.size_m, true);
  m.get("mass_kg", p.mass_kg, Positive{10000.0});
  m.get("drag_coefficient", p.drag_coefficient, NonNegative{});
  double turn_deg = p.max_turn_rate_rps / kDegToRad;
  m.get("max_turn_rate_dps", turn_deg, Positive{});
  p.max_turn_rate_rps = turn_deg * kDegToRad;
  m.get("wing_area_m2", p.wing_area_m2, Positive{});
  m.get("min_speed_mps", p.min_speed_mps, Positive{});
  double bank_deg = p.max_bank_rad / kDegToRad;
  m.get("max_bank_deg", bank_deg, Range{1.0, 75.0});
  p.max_bank_rad = bank_deg * kDegToRad;
  double roll_deg = p.max_roll_rate_rps / kDegToRad;
  m.get("max_roll_rate_dps", roll_deg, Positive{});
  p.max_roll_rate_rps = roll_deg * kDegToRad;
  double climb_deg = p.max_climb_angle_rad / kDegToRad;
  m.get("max_climb_angle_deg", climb_deg, Range{0.1, 45.0});
  p.max_climb_angle_rad = climb_deg * kDegToRad;
  double descent_deg = p.max_descent_angle_rad / kDegToRad;
  m.get("max_descent_angle_deg", descent_deg, Range{0.1, 45.0});
  p.max_descent_angle_rad = descent_deg * kDegToRad;
  m.get("max_thrust_n", p.max_thrust_n, Positive{});
  m.get("max_brake_n", p.max_brake_n, NonNegative{});
  m.get("airspeed_time_constant_s", p.airspeed_time_constant_s, Positive{});
  m.get("bank_time_constant_s", p.bank_time_constant_s, Positive{});
  m.get("climb_time_constant_s", p.climb_time_constant_s, Positive{});
  if (p.min_speed_mps >= p.max_speed_mps) {
    m.fail("min_speed_mps", "must be below max_speed_kmh / 3.6 (" +
                                std::to_string(p.max_speed_mps) + " m/s): a fixed-wing cannot hover");
  }
}

}  // namespace

AirframeParams load_airframe(const std::string& file) {
  YamlMap m = YamlMap::load(file);
  std::string type = "multirotor";
  m.get_choice("type", type, {"multirotor", "fixedwing"});
  AirframeParams p = airframe_preset(airframe_type_from_string(type));
  YamlMap phys = m.child("physics");
  phys.get("gravity", p.physics.gravity);
  phys.get("drag", p.physics.drag);
  phys.get("motor_lag", p.physics.motor_lag);
  phys.finish();
  YamlMap body = m.child(type);
  if (p.type == AirframeType::kMultirotor) {
    read_multirotor(body, p.multirotor);
  } else {
    read_fixedwing(body, p.fixedwing);
  }
  body.finish();
  m.finish();
  return p;
}

}  // namespace coadm::sim
