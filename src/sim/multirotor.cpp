#include "sim/multirotor.hpp"

#include <algorithm>
#include <cmath>

namespace coadm::sim {

using Eigen::Matrix3d;
using Eigen::Quaterniond;
using Eigen::Vector3d;
using Eigen::Vector4d;

namespace {
// Rotor positions (body FLU) and spin signs (+1 CCW -> -z reaction torque).
constexpr double kRotorSx[4] = {+1, -1, -1, +1};
constexpr double kRotorSy[4] = {+1, +1, -1, -1};
constexpr double kRotorSpin[4] = {+1, -1, +1, -1};
}  // namespace

MultirotorModel::MultirotorModel(const MultirotorParams& params, const PhysicsFlags& f)
    : p(params), flags(f) {
  const double ratio = p.torque_coeff / p.thrust_coeff;
  for (int i = 0; i < 4; ++i) {
    const double x = kRotorSx[i] * p.arm_x_m, y = kRotorSy[i] * p.arm_y_m;
    mix(0, i) = 1.0;                     // collective thrust
    mix(1, i) = y;                       // roll torque: y * f
    mix(2, i) = -x;                      // pitch torque: -x * f
    mix(3, i) = -kRotorSpin[i] * ratio;  // yaw reaction torque
  }
  mix_inv = mix.inverse();
  max_horizontal_acc = kGravity * std::tan(p.max_tilt_rad);
  inv_inertia = p.inertia_kgm2.cwiseInverse();
  const Vector3d& s = p.size_m;
  area = {s.y() * s.z(), s.x() * s.z(), s.x() * s.y()};
}

namespace {
// Drag with the body->world rotation matrix already at hand. With
// A(v) = |v_b| . area / |v| the speed cancels: F = -1/2 rho Cd (|v_b| . area) v.
Vector3d drag_r(const MultirotorModel& m, const Matrix3d& r, const Vector3d& v) {
  const Vector3d vb = r.transpose() * v;
  return (-0.5 * kAirDensity * m.p.drag_coefficient * vb.cwiseAbs().dot(m.area)) * v;
}

// Wraps an angle to [-pi, pi]; cheap for the usual small arguments.
double wrap_pi(double a) {
  if (a >= -M_PI && a <= M_PI) return a;
  return std::remainder(a, 2.0 * M_PI);
}
}  // namespace

Vector3d multirotor_drag(const MultirotorModel& m, const Quaterniond& q, const Vector3d& v) {
  const double speed = v.norm();
  if (speed < 1e-12) return Vector3d::Zero();
  const Vector3d vb = q.conjugate() * v;
  const double a = (vb.cwiseAbs().dot(m.area)) / speed;  // projected area normal to v
  return -0.5 * kAirDensity * m.p.drag_coefficient * a * speed * v;
}

MultirotorDeriv multirotor_deriv(const MultirotorModel& m, const MultirotorState& s,
                                 const Vector4d& rotor_cmd) {
  const MultirotorParams& p = m.p;
  MultirotorDeriv d;
  const Vector4d w = m.flags.motor_lag ? s.rotor : rotor_cmd;
  const Vector4d f = p.thrust_coeff * w.cwiseProduct(w);
  const Vector4d wrench = m.mix * f;  // [T, tx, ty, tz]

  const Matrix3d r = s.att.toRotationMatrix();
  Vector3d force = r.col(2) * wrench(0);
  if (m.flags.drag) force += drag_r(m, r, s.vel);
  d.dpos = s.vel;
  d.dvel = force / p.mass_kg;
  if (m.flags.gravity) d.dvel.z() -= kGravity;

  // Quaternion kinematics: dq/dt = 1/2 q (x) (0, w).
  const Vector3d& om = s.omega;
  const Quaterniond& q = s.att;
  d.dq = 0.5 * Vector4d(-q.x() * om.x() - q.y() * om.y() - q.z() * om.z(),
                        q.w() * om.x() + q.y() * om.z() - q.z() * om.y(),
                        q.w() * om.y() + q.z() * om.x() - q.x() * om.z(),
                        q.w() * om.z() + q.x() * om.y() - q.y() * om.x());

  // Euler's equations with diagonal inertia.
  const Vector3d jw = p.inertia_kgm2.cwiseProduct(om);
  const Vector3d torque(wrench(1), wrench(2), wrench(3));
  d.domega = m.inv_inertia.cwiseProduct(torque - om.cross(jw));

  d.drotor = m.flags.motor_lag ? Vector4d((rotor_cmd - s.rotor) / p.motor_time_constant_s)
                               : Vector4d::Zero();
  return d;
}

namespace {
MultirotorState advance(const MultirotorState& s, const MultirotorDeriv& d, double h) {
  MultirotorState o;
  o.pos = s.pos + h * d.dpos;
  o.vel = s.vel + h * d.dvel;
  o.att = Quaterniond(s.att.w() + h * d.dq(0), s.att.x() + h * d.dq(1), s.att.y() + h * d.dq(2),
                      s.att.z() + h * d.dq(3));
  o.omega = s.omega + h * d.domega;
  o.rotor = s.rotor + h * d.drotor;
  return o;
}
}  // namespace

void multirotor_step(const MultirotorModel& m, MultirotorState& s, const Vector4d& rotor_cmd,
                     double dt) {
  const MultirotorDeriv k1 = multirotor_deriv(m, s, rotor_cmd);
  const MultirotorDeriv k2 = multirotor_deriv(m, advance(s, k1, 0.5 * dt), rotor_cmd);
  const MultirotorDeriv k3 = multirotor_deriv(m, advance(s, k2, 0.5 * dt), rotor_cmd);
  const MultirotorDeriv k4 = multirotor_deriv(m, advance(s, k3, dt), rotor_cmd);
  const double h = dt / 6.0;
  s.pos += h * (k1.dpos + 2 * k2.dpos + 2 * k3.dpos + k4.dpos);
  s.vel += h * (k1.dvel + 2 * k2.dvel + 2 * k3.dvel + k4.dvel);
  const Vector4d dq = h * (k1.dq + 2 * k2.dq + 2 * k3.dq + k4.dq);
  s.att = Quaterniond(s.att.w() + dq(0), s.att.x() + dq(1), s.att.y() + dq(2), s.att.z() + dq(3));
  s.att.normalize();
  s.omega += h * (k1.domega + 2 * k2.domega + 2 * k3.domega + k4.domega);
  s.rotor += h * (k1.drotor + 2 * k2.drotor + 2 * k3.drotor + k4.drotor);
  if (!m.flags.motor_lag) s.rotor = rotor_cmd;
}

MultirotorCommand clamp_command(const MultirotorParams& p, const Vector3d& vel, double yaw_rate) {
  MultirotorCommand c;
  c.vel_world = vel;
  c.vel_world.z() = std::clamp(c.vel_world.z(), -p.max_climb_rate_mps, p.max_climb_rate_mps);
  const double speed = c.vel_world.norm();
  if (speed > p.max_speed_mps) c.vel_world *= p.max_speed_mps / speed;
  c.yaw_rate = std::clamp(yaw_rate, -p.max_yaw_rate_cmd_rps, p.max_yaw_rate_cmd_rps);
  return c;
}

Vector4d multirotor_control(const MultirotorModel& m, const MultirotorState& s,
                            const MultirotorCommand& cmd, MultirotorControllerState& c,
                            double dt) {
  const MultirotorParams& p = m.p;
  const double g = m.flags.gravity ? kGravity : 0.0;
  const Matrix3d r = s.att.toRotationMatrix();

  // Velocity loop: PI on velocity error plus drag feed-forward at the command.
  const Vector3d err = cmd.vel_world - s.vel;
  Vector3d acc = p.k_vel * err + p.k_vel_i * c.vel_integral;
  // Speed governor (saturation at max speed): the acceleration along the
  // velocity may not exceed k_gov (0.995 v_max - |v|), k_gov = 1.5/s (slower
  // than the ~0.25 s attitude lag), so the speed approaches the limit from
  // below, with 0.5% left for the attitude lag, and is braked back if it ever
  // passes it.
  const double speed = s.vel.norm();
  if (speed > 0.5 * p.max_speed_mps) {
    const Vector3d dir = s.vel / speed;
    const double along = acc.dot(dir), allowed = 1.5 * (0.995 * p.max_speed_mps - speed);
    if (along > allowed) acc -= (along - allowed) * dir;
  }
  if (m.flags.drag) acc -= drag_r(m, r, cmd.vel_world) / p.mass_kg;
  // Acceleration envelope: tilt limit horizontally, [-0.5 g, +0.8 g] vertically.
  const double a_h_max = m.max_horizontal_acc;
  const double ah = acc.head<2>().norm();
  const bool saturated = ah > a_h_max;
  if (saturated) acc.head<2>() *= a_h_max / ah;
  acc.z() = std::clamp(acc.z(), -0.5 * kGravity, 0.8 * kGravity);
  // Anti-windup: integrate only near the setpoint and when not saturated, so
  // the integrator trims model error instead of storing the transient.
  if (!saturated && err.cwiseAbs().maxCoeff() < 0.3) {
    c.vel_integral += err * dt;
    const double lim = 0.3 / std::max(p.k_vel_i, 1e-9);  // at most 0.3 m/s^2 of trim
    c.vel_integral = c.vel_integral.cwiseMax(-lim).cwiseMin(lim);
  }

  // Desired thrust vector and attitude (body z along thrust, yaw setpoint).
  // Yaw setpoint integrates the commanded rate but stays within 0.5 rad of the
  // actual yaw (anti-windup when the rotors cannot deliver the yaw torque).
  const double yaw_now = std::atan2(r(1, 0), r(0, 0));
  const double lead = std::clamp(wrap_pi(c.yaw_setpoint + cmd.yaw_rate * dt - yaw_now), -0.5, 0.5);
  c.yaw_setpoint = wrap_pi(yaw_now + lead);
  Vector3d f_des = p.mass_kg * (acc + Vector3d(0, 0, g));
  if (f_des.z() < 0.1 * p.mass_kg * kGravity) f_des.z() = 0.1 * p.mass_kg * kGravity;
  const Vector3d z_des = f_des.normalized();
  const Vector3d x_c(std::cos(c.yaw_setpoint), std::sin(c.yaw_setpoint), 0.0);
  Vector3d y_des = z_des.cross(x_c);
  y_des.normalize();
  const Vector3d x_des = y_des.cross(z_des);
  Matrix3d r_des;
  r_des << x_des, y_des, z_des;

  // Attitude loop: e_R = 1/2 vee(R_d^T R - R^T R_d) -> body-rate setpoint.
  const Matrix3d e = 0.5 * (r_des.transpose() * r - r.transpose() * r_des);
  const Vector3d e_r(e(2, 1), e(0, 2), e(1, 0));
  Vector3d rate_sp = -p.k_att * e_r;
  rate_sp.z() += cmd.yaw_rate * r.col(2).z();  // yaw-rate feed-forward
  rate_sp = rate_sp.cwiseMax(-p.max_angular_rate_rps).cwiseMin(p.max_angular_rate_rps);

  // Rate loop: torque = J k_rate (w_sp - w) + w x J w.
  const Vector3d jw = p.inertia_kgm2.cwiseProduct(s.omega);
  const Vector3d torque =
      p.inertia_kgm2.cwiseProduct(p.k_rate * (rate_sp - s.omega)) + s.omega.cross(jw);
  const double thrust = std::max(0.0, f_des.dot(r.col(2)));

  // Mixer with priorities: collective thrust first, then roll/pitch, then
  // yaw. Each lower-priority part is scaled down just enough to keep every
  // rotor thrust inside [0, f_max], so saturation never costs attitude
  // control for the sake of yaw.
  const double f_max = p.thrust_coeff * p.max_rotor_speed_rps * p.max_rotor_speed_rps;
  const Vector4d f_t = m.mix_inv * Vector4d(std::min(thrust, 4.0 * f_max), 0, 0, 0);
  const Vector4d f_rp = m.mix_inv * Vector4d(0, torque.x(), torque.y(), 0);
  const Vector4d f_y = m.mix_inv * Vector4d(0, 0, 0, torque.z());
  // Largest s in [0, 1] with base + s * part inside the bounds.
  auto fit = [f_max](const Vector4d& base, const Vector4d& part) {
    double s = 1.0;
    for (int i = 0; i < 4; ++i) {
      if (part(i) > 1e-12) s = std::min(s, std::max(0.0, (f_max - base(i)) / part(i)));
      if (part(i) < -1e-12) s = std::min(s, std::max(0.0, -base(i) / part(i)));
    }
    return s;
  };
  const Vector4d f_a = f_t + fit(f_t, f_rp) * f_rp;
  const Vector4d f = f_a + fit(f_a, f_y) * f_y;
  Vector4d w;
  for (int i = 0; i < 4; ++i) w(i) = std::sqrt(std::clamp(f(i), 0.0, f_max) / p.thrust_coeff);
  return w;
}

MultirotorState multirotor_hover_state(const MultirotorModel& m, const Vector3d& pos, double yaw) {
  MultirotorState s;
  s.pos = pos;
  s.att = Quaterniond(Eigen::AngleAxisd(yaw, Vector3d::UnitZ()));
  s.rotor = Vector4d::Constant(m.p.hover_rotor_speed());
  return s;
}

Vector3d quat_to_rpy(const Quaterniond& q) {
  const double sinr = 2.0 * (q.w() * q.x() + q.y() * q.z());
  const double cosr = 1.0 - 2.0 * (q.x() * q.x() + q.y() * q.y());
  const double sinp = std::clamp(2.0 * (q.w() * q.y() - q.z() * q.x()), -1.0, 1.0);
  const double siny = 2.0 * (q.w() * q.z() + q.x() * q.y());
  const double cosy = 1.0 - 2.0 * (q.y() * q.y() + q.z() * q.z());
  return {std::atan2(sinr, cosr), std::asin(sinp), std::atan2(siny, cosy)};
}

}  // namespace coadm::sim
