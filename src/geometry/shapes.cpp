// Analytic ray and distance queries of cylinders, boxes and spheres.
#include "geometry/geometry.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <charconv>
#include <cmath>
#include <fstream>
#include <string_view>
#include <type_traits>
#include <utility>

#include "core/error.hpp"

#include "geometry/internal.hpp"

namespace coadm::geom {

using namespace internal;

namespace internal {

// Box ray test in the box frame given cos/sin of its yaw.
double ray_box_cs(const Box& b, double c, double s, const Vec3& o, const Vec3& d, double t_max) {
  // World -> box frame: rotate by -yaw about z.
  const Vec3 r = o - b.center;
  const double ox = c * r.x() + s * r.y(), oy = -s * r.x() + c * r.y();
  const double dx = c * d.x() + s * d.y(), dy = -s * d.x() + c * d.y();
  const Vec3& h = b.half_extent;
  double tn = -kInf, tf = kInf;
  if (!clip_slab(ox, dx, -h.x(), h.x(), tn, tf)) return kInf;
  if (!clip_slab(oy, dy, -h.y(), h.y(), tn, tf)) return kInf;
  if (!clip_slab(r.z(), d.z(), -h.z(), h.z(), tn, tf)) return kInf;
  return first_entry(tn, tf, t_max);
}

double distance_box_cs(const Box& b, double c, double s, const Vec3& p, Vec3* closest) {
  const Vec3 r = p - b.center;
  const Vec3 q(c * r.x() + s * r.y(), -s * r.x() + c * r.y(), r.z());
  const Vec3& h = b.half_extent;
  const Vec3 e = q.cwiseAbs() - h;  // per-axis signed excess
  double dist;
  Vec3 ql;
  if ((e.array() <= 0.0).all()) {
    // Inside: the nearest face is the one with the largest (least negative) excess.
    int a;
    dist = e.maxCoeff(&a);
    ql = q;
    ql[a] = q[a] >= 0.0 ? h[a] : -h[a];
  } else {
    ql = q.cwiseMax(-h).cwiseMin(h);
    dist = e.cwiseMax(0.0).norm();
  }
  if (closest) {
    // Box frame -> world: rotate by +yaw.
    *closest = b.center + Vec3(c * ql.x() - s * ql.y(), s * ql.x() + c * ql.y(), ql.z());
  }
  return dist;
}

}  // namespace internal

double ray_cylinder(const Cylinder& c, const Vec3& o, const Vec3& d, double t_max) {
  const double ox = o.x() - c.base.x(), oy = o.y() - c.base.y(), oz = o.z() - c.base.z();
  double tn = -kInf, tf = kInf;
  // Caps: the slab 0 <= z <= height.
  if (!clip_slab(oz, d.z(), 0.0, c.height, tn, tf)) return kInf;
  // Side: (ox + t dx)^2 + (oy + t dy)^2 <= r^2, i.e. a t^2 + 2 b t + k <= 0.
  const double a = d.x() * d.x() + d.y() * d.y();
  const double k = ox * ox + oy * oy - c.radius * c.radius;
  if (a == 0.0) {
    if (k > 0.0) return kInf;
  } else {
    const double b = ox * d.x() + oy * d.y();
    const double disc = b * b - a * k;
    if (disc < 0.0) return kInf;
    // Numerically stable roots: q = -(b + sign(b) sqrt(disc)), t = q / a and k / q.
    const double q = -(b + std::copysign(std::sqrt(disc), b));
    double t0 = q / a;
    double t1 = q != 0.0 ? k / q : t0;
    if (t0 > t1) std::swap(t0, t1);
    tn = std::max(tn, t0);
    tf = std::min(tf, t1);
  }
  return first_entry(tn, tf, t_max);
}

double ray_box(const Box& b, const Vec3& o, const Vec3& d, double t_max) {
  return ray_box_cs(b, std::cos(b.yaw), std::sin(b.yaw), o, d, t_max);
}

double ray_sphere(const Sphere& s, const Vec3& o, const Vec3& d, double t_max) {
  const Vec3 oc = o - s.center;
  const double k = oc.squaredNorm() - s.radius * s.radius;
  if (k <= 0.0) return t_max >= 0.0 ? 0.0 : kInf;  // starts inside
  const double b = oc.dot(d);
  if (b >= 0.0) return kInf;  // outside and moving away
  const double disc = b * b - k;
  if (disc < 0.0) return kInf;
  // Near root -b - sqrt(disc), written as k / (sqrt(disc) - b) to avoid cancellation.
  const double t = k / (std::sqrt(disc) - b);
  return t <= t_max ? t : kInf;
}

double distance_cylinder(const Cylinder& c, const Vec3& p, Vec3* closest) {
  const double qx = p.x() - c.base.x(), qy = p.y() - c.base.y(), qz = p.z() - c.base.z();
  const double rho = std::hypot(qx, qy);
  const double dr = rho - c.radius;                // signed radial excess
  const double dz = std::max(-qz, qz - c.height);  // signed axial excess
  // Unit radial direction (any direction on the axis).
  const double ux = rho > 0.0 ? qx / rho : 1.0, uy = rho > 0.0 ? qy / rho : 0.0;
  double dist, cr, cz;  // distance, closest point radius and height
  if (dr <= 0.0 && dz <= 0.0) {
    // Inside: the nearer of the side and the caps.
    if (dr >= dz) {
      dist = dr;
      cr = c.radius;
      cz = qz;
    } else {
      dist = dz;
      cr = rho;
      cz = (qz < 0.5 * c.height) ? 0.0 : c.height;
    }
  } else {
    const double er = std::max(dr, 0.0), ez = std::max(dz, 0.0);
    dist = std::sqrt(er * er + ez * ez);
    cr = std::min(rho, c.radius);
    cz = std::clamp(qz, 0.0, c.height);
  }
  if (closest) *closest = c.base + Vec3(cr * ux, cr * uy, cz);
  return dist;
}

double distance_box(const Box& b, const Vec3& p, Vec3* closest) {
  return distance_box_cs(b, std::cos(b.yaw), std::sin(b.yaw), p, closest);
}

double distance_sphere(const Sphere& s, const Vec3& p, Vec3* closest) {
  const Vec3 r = p - s.center;
  const double n = r.norm();
  if (closest) *closest = s.center + (n > 0.0 ? (s.radius / n) * r : Vec3(s.radius, 0.0, 0.0));
  return n - s.radius;
}

const char* to_string(ShapeKind k) {
  switch (k) {
    case ShapeKind::kCylinder:
      return "cylinder";
    case ShapeKind::kBox:
      return "box";
    case ShapeKind::kSphere:
      return "sphere";
    case ShapeKind::kMesh:
      return "mesh";
  }
  return "unknown";
}

}  // namespace coadm::geom
