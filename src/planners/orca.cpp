#include "planners/orca.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

#include "sim/actions.hpp"

namespace coadm::planners {

namespace {

// Squared lengths and dot products below this count as zero (the LP works in
// m/s, so 1e-10 is far below any velocity that matters).
constexpr double kEps = 1e-10;

// A line point + t direction in velocity space (direction unit).
struct Line {
  Vector3d point, direction;
};

// How far v lies on the wrong side of plane p (> 0: violated) [m/s].
double violation(const Plane& p, const Vector3d& v) { return p.normal.dot(p.point - v); }

// 1-D program on a line inside plane planes[plane_no] and the ball: the
// interval of t allowed by planes [0, plane_no), then the optimum. With
// direction_opt, opt is a direction to go furthest along, otherwise the
// point to come closest to. False when the interval is empty.
bool lp1(std::span<const Plane> planes, size_t plane_no, const Line& line, double radius,
         const Vector3d& opt, bool direction_opt, Vector3d& result) {
  const double dot = line.point.dot(line.direction);
  const double disc = dot * dot + radius * radius - line.point.squaredNorm();
  if (disc < 0.0) return false;  // the line misses the speed ball
  const double sq = std::sqrt(disc);
  double t_left = -dot - sq, t_right = -dot + sq;
  for (size_t i = 0; i < plane_no; ++i) {
    const double num = (planes[i].point - line.point).dot(planes[i].normal);
    const double den = line.direction.dot(planes[i].normal);
    if (den * den <= kEps) {
      if (num > 0.0) return false;  // parallel and on the wrong side
      continue;
    }
    const double t = num / den;
    if (den > 0.0) {
      t_left = std::max(t_left, t);
    } else {
      t_right = std::min(t_right, t);
    }
    if (t_left > t_right) return false;
  }
  if (direction_opt) {
    result = line.point + (opt.dot(line.direction) > 0.0 ? t_right : t_left) * line.direction;
  } else {
    const double t = line.direction.dot(opt - line.point);
    result = line.point + std::clamp(t, t_left, t_right) * line.direction;
  }
  return true;
}

// 2-D program inside plane planes[plane_no] (a disc of the ball), subject to
// planes [0, plane_no). False when infeasible.
bool lp2(std::span<const Plane> planes, size_t plane_no, double radius, const Vector3d& opt,
         bool direction_opt, Vector3d& result) {
  const Plane& pl = planes[plane_no];
  const double plane_dist = pl.point.dot(pl.normal);
  const double plane_dist_sq = plane_dist * plane_dist;
  const double radius_sq = radius * radius;
  if (plane_dist_sq > radius_sq) return false;  // plane beyond the ball
  const double plane_radius_sq = radius_sq - plane_dist_sq;
  const Vector3d plane_center = plane_dist * pl.normal;
  // Optimum within the disc, ignoring the other planes.
  if (direction_opt) {
    const Vector3d in_plane = opt - opt.dot(pl.normal) * pl.normal;
    const double len_sq = in_plane.squaredNorm();
    result = len_sq <= kEps ? plane_center
                            : Vector3d(plane_center + std::sqrt(plane_radius_sq / len_sq) * in_plane);
  } else {
    const Vector3d in_plane = opt + (pl.point - opt).dot(pl.normal) * pl.normal;
    if (in_plane.squaredNorm() > radius_sq) {
      const Vector3d r = in_plane - plane_center;
      const double r_sq = r.squaredNorm();
      result = r_sq <= kEps ? plane_center
                            : Vector3d(plane_center + std::sqrt(plane_radius_sq / r_sq) * r);
    } else {
      result = in_plane;
    }
  }
  // Incrementally add the earlier planes: a violated one moves the optimum
  // onto the line where it meets this plane.
  for (size_t i = 0; i < plane_no; ++i) {
    if (violation(planes[i], result) <= 0.0) continue;
    const Vector3d cross = planes[i].normal.cross(pl.normal);
    if (cross.squaredNorm() <= kEps) return false;  // opposite parallel planes
    Line line;
    line.direction = cross.normalized();
    const Vector3d line_normal = line.direction.cross(pl.normal);
    line.point = pl.point + ((planes[i].point - pl.point).dot(planes[i].normal) /
                             line_normal.dot(planes[i].normal)) * line_normal;
    if (!lp1(planes, i, line, radius, opt, direction_opt, result)) return false;
  }
  return true;
}

// 3-D program: planes added in order; returns planes.size() on success or
// the index of the plane that made it infeasible (result then holds the
// optimum of the planes before it).
size_t lp3(std::span<const Plane> planes, double radius, const Vector3d& opt, bool direction_opt,
           Vector3d& result) {
  if (direction_opt) {
    result = opt * radius;  // opt is a unit direction here
  } else if (opt.squaredNorm() > radius * radius) {
    result = opt.normalized() * radius;
  } else {
    result = opt;
  }
  for (size_t i = 0; i < planes.size(); ++i) {
    if (violation(planes[i], result) <= 0.0) continue;
    const Vector3d before = result;
    if (!lp2(planes, i, radius, opt, direction_opt, result)) {
      result = before;
      return i;
    }
  }
  return planes.size();
}

// Fallback program (infeasible case): from plane begin on, minimizes the
// largest violation of the soft planes [n_hard, size) while keeping the hard
// planes [0, n_hard): for each plane that is violated more than the current
// worst, a 3-D program in the bisectors "violation of j <= violation of i"
// (j < i) pushes the velocity as far into plane i as they allow.
void lp4(std::span<const Plane> planes, size_t begin, size_t n_hard, double radius,
         Vector3d& result, std::vector<Plane>& proj) {
  double distance = 0.0;
  for (size_t i = begin; i < planes.size(); ++i) {
    if (violation(planes[i], result) <= distance) continue;
    proj.assign(planes.begin(), planes.begin() + static_cast<std::ptrdiff_t>(n_hard));
    for (size_t j = n_hard; j < i; ++j) {
      Plane p;
      const Vector3d cross = planes[j].normal.cross(planes[i].normal);
      if (cross.squaredNorm() <= kEps) {
        if (planes[i].normal.dot(planes[j].normal) > 0.0) continue;  // same direction
        p.point = 0.5 * (planes[i].point + planes[j].point);          // opposite
      } else {
        const Vector3d line_normal = cross.cross(planes[i].normal);
        p.point = planes[i].point + ((planes[j].point - planes[i].point).dot(planes[j].normal) /
                                     line_normal.dot(planes[j].normal)) * line_normal;
      }
      p.normal = (planes[j].normal - planes[i].normal).normalized();
      proj.push_back(p);
    }
    const Vector3d before = result;
    if (lp3(proj, radius, planes[i].normal, true, result) < proj.size()) {
      result = before;  // numerical corner case: keep the previous answer
    }
    distance = violation(planes[i], result);
  }
}

// A horizontal unit vector to the right of direction a (a x up); for a
// vertical a, a x east.
Vector3d right_of(const Vector3d& a) {
  Vector3d r = a.cross(Vector3d::UnitZ());
  if (r.squaredNorm() < 1e-12) r = a.cross(Vector3d::UnitX());
  return r.normalized();
}

// ORCA half-space of a vertical box (rotated about z) beside the UAV, in
// the horizontal plane: its velocity obstacle is the cone between the two
// tangents ("legs") to the footprint inflated by pad, truncated where the
// approach toward the closest point would take tau. The complement of the
// VO is the union of three half-spaces: left of the left leg, right of the
// right leg, and the cut-off v . n >= -clearance / tau (n the horizontal
// normal at the closest point). As in ORCA, the one nearest to the current
// velocity is taken. False when the UAV is inside the inflated footprint or
// too close for legs (the caller then uses the plain cut-off half-space).
bool box_plane(const geom::Box& b, double pad, const Vector3d& pos, const Vector3d& vel,
               const Vector3d& closest, double clearance, double tau, double head_on_rad, Plane& out) {
  Vector3d n(pos.x() - closest.x(), pos.y() - closest.y(), 0.0);
  const double n_len = n.norm();
  if (clearance <= 0.0 || n_len < 1e-9) return false;
  n /= n_len;
  // Angular extent of the inflated footprint: the four corner discs.
  const double c = std::cos(b.yaw), s = std::sin(b.yaw);
  const double hx = b.half_extent.x(), hy = b.half_extent.y();
  const double h0 = std::atan2(b.center.y() - pos.y(), b.center.x() - pos.x());
  double left = -M_PI, right = M_PI;
  for (double sx : {-1.0, 1.0}) {
    for (double sy : {-1.0, 1.0}) {
      const double dx = b.center.x() + c * sx * hx - s * sy * hy - pos.x();
      const double dy = b.center.y() + s * sx * hx + c * sy * hy - pos.y();
      const double d = std::hypot(dx, dy);
      if (d <= pad) return false;
      const double rel = std::remainder(std::atan2(dy, dx) - h0, 2.0 * M_PI);
      const double widen = std::asin(pad / d);
      left = std::max(left, rel + widen);
      right = std::min(right, rel - widen);
    }
  }
  if (left - right >= M_PI - 1e-3) return false;
  const double hl = h0 + left, hr = h0 + right;
  // Normals pointing out of the cone: left of the left leg, right of the right.
  const Vector3d n_left(-std::sin(hl), std::cos(hl), 0.0);
  const Vector3d n_right(std::sin(hr), -std::cos(hr), 0.0);
  const double s_cut = vel.dot(n) + clearance / tau;
  const double s_left = vel.dot(n_left), s_right = vel.dot(n_right);
  Plane cut{-(clearance / tau) * n, n}, leg_left{Vector3d::Zero(), n_left}, leg_right{Vector3d::Zero(), n_right};
  if (s_cut >= 0.0) {
    out = cut;  // no contact within tau on the current velocity
  } else if (s_left >= 0.0) {
    out = leg_left;  // passing left of it
  } else if (s_right >= 0.0) {
    out = leg_right;
  } else {
    // Inside the VO: the least violated; near-symmetric legs pass on the right.
    const double tie = std::tan(std::max(head_on_rad, 1e-6)) * vel.head<2>().norm();
    out = s_right >= s_left - tie ? leg_right : leg_left;
    if (s_cut > std::max(s_left, s_right)) out = cut;
  }
  return true;
}

}  // namespace

OrcaLpResult solve_orca_lp(std::span<const Plane> planes, double max_speed,
                           const Vector3d& preferred, size_t n_hard, std::vector<Plane>& scratch) {
  COADM_ASSERT(max_speed > 0.0);
  n_hard = std::min(n_hard, planes.size());
  OrcaLpResult r;
  const size_t failed = lp3(planes, max_speed, preferred, false, r.velocity);
  if (failed < planes.size()) {
    r.feasible = false;
    // Hard planes infeasible among themselves: relax everything.
    const size_t hard = failed < n_hard ? 0 : n_hard;
    lp4(planes, failed, hard, max_speed, r.velocity, scratch);
  }
  return r;
}

Vector3d solve_orca_lp(const std::vector<Plane>& planes, double max_speed, const Vector3d& preferred) {
  std::vector<Plane> scratch;
  return solve_orca_lp(planes, max_speed, preferred, 0, scratch).velocity;
}

Plane orca_plane(const Vector3d& rel_pos, const Vector3d& rel_vel_in, const Vector3d& own_vel,
                 double radius, double tau, double share, double step_s, double head_on_rad) {
  const double dist_sq = rel_pos.squaredNorm();
  const double radius_sq = radius * radius;
  Vector3d rel_vel = rel_vel_in;
  // Right-hand rule: an approach (nearly) along the line of centres gets a
  // perpendicular component to the right, so the velocity obstacle has a
  // well-defined nearest side that both UAVs agree on.
  if (dist_sq > kEps) {
    const Vector3d a = rel_pos / std::sqrt(dist_sq);
    const double along = rel_vel.dot(a);
    const double tan_h = std::tan(std::max(head_on_rad, 1e-6));
    const Vector3d perp = rel_vel - along * a;
    if (along > 0.0 && perp.norm() < tan_h * along) {
      const Vector3d right = right_of(a);
      rel_vel = along * a + (perp - perp.dot(right) * right) + tan_h * along * right;
    }
  }
  Vector3d u, normal;
  if (dist_sq > radius_sq) {
    // No overlap: velocity obstacle = cone toward the other truncated at tau.
    const Vector3d w = rel_vel - rel_pos / tau;  // from the cut-off sphere's centre
    const double w_sq = w.squaredNorm();
    const double dot = w.dot(rel_pos);
    if (dot < 0.0 && dot * dot > radius_sq * w_sq) {
      // Nearest boundary point on the cut-off sphere (centre rel_pos/tau, radius R/tau).
      const double w_len = std::sqrt(w_sq);
      normal = w / w_len;
      u = (radius / tau - w_len) * normal;
    } else {
      // Nearest boundary point on the cone: the sphere t (rel_pos, R) touching
      // the cone whose normal line passes through rel_vel, t the larger root
      // of dist^2 t^2 - 2 b t + (b^2 - R^2 |v|^2)/(dist^2 - R^2) = 0.
      const double b = rel_pos.dot(rel_vel);
      const double cross_len = rel_pos.cross(rel_vel).norm();
      const double t = (b + radius * cross_len / std::sqrt(dist_sq - radius_sq)) / dist_sq;
      const Vector3d ww = rel_vel - t * rel_pos;
      const double ww_len = ww.norm();
      normal = ww_len > 1e-12 ? Vector3d(ww / ww_len) : right_of(rel_pos);
      u = (radius * t - ww_len) * normal;
    }
  } else {
    // Overlap: leave the combined radius within one step.
    const Vector3d w = rel_vel - rel_pos / step_s;
    const double w_len = w.norm();
    normal = w_len > 1e-12 ? Vector3d(w / w_len) : Vector3d(-right_of(rel_pos));
    u = (radius / step_s - w_len) * normal;
  }
  // The boundary point was found for the (tie-broken) rel_vel; the plane
  // passes own_vel + share * (boundary point - true rel_vel).
  Plane p;
  p.normal = normal;
  p.point = own_vel + share * (u + (rel_vel - rel_vel_in));
  return p;
}

// ---- Parameters ------------------------------------------------------------

void OrcaAirframeParams::read(YamlMap m) {
  m.get("time_horizon_s", time_horizon_s, Positive{});
  m.get("obstacle_time_horizon_s", obstacle_time_horizon_s, Positive{});
  m.get("neighbour_radius_m", neighbour_radius_m, NonNegative{});
  m.get("cruise_speed_frac", cruise_speed_frac, Range{0.01, 1.0});
  m.get("formation_gain", formation_gain, NonNegative{});
  m.get("detour_margin_m", detour_margin_m, NonNegative{});
  m.get("goal_approach_s", goal_approach_s, NonNegative{});
  m.finish();
}

void OrcaParams::read(YamlMap& m) {
  m.get("yaw_gain", yaw_gain, NonNegative{});
  m.get("head_on_deg", head_on_deg, Range{0.0, 45.0});
  m.get("ground_clearance_m", ground_clearance_m, NonNegative{});
  m.get("detour", detour);
  m.get("static_neighbour_frac", static_neighbour_frac, Range{0.0, 1.0});
  m.get("parked_radius_m", parked_radius_m, NonNegative{});
  m.get("fixedwing_min_speed_repair", fixedwing_min_speed_repair);
  multirotor.read(m.child("multirotor"));
  fixedwing.read(m.child("fixedwing"));
}

// ---- The policy --------------------------------------------------------------

OrcaPolicy::OrcaPolicy(OrcaParams p) : p_(p) {
  obstacles_.reserve(256);
  circles_.reserve(256);
  rects_.reserve(256);
  planes_.reserve(320);
  lp_scratch_.reserve(320);
}

Vector3d OrcaPolicy::detour_direction(const sim::LocalView& v, const OrcaAirframeParams& ap,
                                      const Vector3d& dir) {
  const double dir_h = dir.head<2>().norm();
  if (dir_h < 1e-6) return dir;  // vertical: nothing to go around
  const double body = v.airframe->body_radius();
  // Inflated footprints of the sensed obstacles that reach the flight level:
  // discs for cylinders and spheres, rectangles for boxes.
  circles_.clear();
  rects_.clear();
  for (const ObstaclePoint& op : obstacles_) {
    const geom::Obstacle& o = v.field->obstacle(op.id);
    const double pad = op.margin + body + ap.detour_margin_m;
    if (o.bounds.hi.z() + pad < v.pos.z() || o.bounds.lo.z() - pad > v.pos.z()) continue;
    switch (o.kind) {
      case geom::ShapeKind::kCylinder: {
        const geom::Cylinder& c = v.field->cylinders()[static_cast<size_t>(o.shape_index)];
        circles_.push_back({c.base.x(), c.base.y(), c.radius + pad});
        break;
      }
      case geom::ShapeKind::kSphere: {
        const geom::Sphere& sp = v.field->spheres()[static_cast<size_t>(o.shape_index)];
        circles_.push_back({sp.center.x(), sp.center.y(), sp.radius + pad});
        break;
      }
      case geom::ShapeKind::kBox: {
        const geom::Box& bx = v.field->boxes()[static_cast<size_t>(o.shape_index)];
        // Walls (longer than the sensing range) would block every way
        // along them; they are left to the half-spaces.
        if (bx.half_extent.head<2>().maxCoeff() > 0.5 * v.sensing_range) break;
        rects_.push_back({bx.center.x(), bx.center.y(), std::cos(bx.yaw), std::sin(bx.yaw),
                          bx.half_extent.x() + pad, bx.half_extent.y() + pad});
        break;
      }
      case geom::ShapeKind::kMesh:
        break;  // terrain and rubble: left to the half-spaces
    }
  }
  if (circles_.empty() && rects_.empty()) return dir;

  const double px = v.pos.x(), py = v.pos.y();
  const double look = std::min(v.sensing_range, (v.goal - v.pos).head<2>().norm());
  // Free distance along heading (c, s) within the look-ahead (0 when inside
  // a footprint and heading further in).
  auto free_along = [&](double c, double s) {
    double free = look;
    for (const Circle& k : circles_) {
      const double rx = k.x - px, ry = k.y - py;
      const double along = rx * c + ry * s;
      const double d_sq = rx * rx + ry * ry;
      const double r_sq = k.r * k.r;
      if (d_sq < r_sq) {
        if (along > 0.0) return 0.0;
        continue;
      }
      if (along <= 0.0) continue;
      const double perp_sq = d_sq - along * along;
      if (perp_sq >= r_sq) continue;
      free = std::min(free, along - std::sqrt(r_sq - perp_sq));
    }
    for (const Rect& r : rects_) {
      // Ray in the box frame, slab test.
      const double ox = r.c * (px - r.x) + r.s * (py - r.y), oy = -r.s * (px - r.x) + r.c * (py - r.y);
      const double dx = r.c * c + r.s * s, dy = -r.s * c + r.c * s;
      const double ex = std::abs(ox) - r.hx, ey = std::abs(oy) - r.hy;
      if (ex < 0.0 && ey < 0.0) {
        // Inside: blocked when heading further in through the nearest face.
        const bool x_face = ex > ey;
        if ((x_face ? dx * ox : dy * oy) < 0.0) return 0.0;
        continue;
      }
      double t0 = 0.0, t1 = free;
      for (auto [o, d, h] : {std::array<double, 3>{ox, dx, r.hx}, std::array<double, 3>{oy, dy, r.hy}}) {
        if (std::abs(d) < 1e-12) {
          if (std::abs(o) > h) t0 = t1 + 1.0;  // parallel and outside the slab
          continue;
        }
        double ta = (-h - o) / d, tb = (h - o) / d;
        if (ta > tb) std::swap(ta, tb);
        t0 = std::max(t0, ta);
        t1 = std::min(t1, tb);
      }
      if (t0 <= t1) free = std::min(free, t0);
    }
    return free;
  };
  const double hg = std::atan2(dir.y(), dir.x());
  if (free_along(std::cos(hg), std::sin(hg)) >= look) return dir;

  // Candidate headings: tangents to every disc on both sides, just outside
  // every rectangle corner. The best free one wins,
  // scored by closeness to the wanted heading, to the current heading
  // (hysteresis; the fixed-wing cannot turn fast) and a hair to the right
  // (symmetric ties); if none is free, the one that is free longest.
  const double speed_h = v.vel.head<2>().norm();
  const double hv = speed_h > 0.3 ? std::atan2(v.vel.y(), v.vel.x()) : hg;
  double best_score = -1e9, best_h = hg, best_dist = -1.0;
  bool best_free = false;
  auto consider = [&](double h) {
    const double free = free_along(std::cos(h), std::sin(h));
    const bool is_free = free >= look;
    const double score = std::cos(h - hg) + 0.5 * std::cos(h - hv) + 1e-3 * std::sin(hg - h);
    const bool better = is_free ? (!best_free || score > best_score)
                                : (!best_free && (free > best_dist + 1e-9 ||
                                                  (free > best_dist - 1e-9 && score > best_score)));
    if (better) {
      best_free = is_free;
      best_score = score;
      best_dist = free;
      best_h = h;
    }
  };
  for (const Circle& k : circles_) {
    const double rx = k.x - px, ry = k.y - py;
    const double d = std::hypot(rx, ry);
    const double rt = 1.02 * k.r + 0.01;  // just outside, so the tangent is free of its own disc
    const double alpha = d > rt ? std::asin(rt / d) : 0.5 * M_PI;
    const double hc = std::atan2(ry, rx);
    consider(hc - alpha);
    consider(hc + alpha);
  }
  for (const Rect& r : rects_) {
    for (double sx : {-1.0, 1.0}) {
      for (double sy : {-1.0, 1.0}) {
        const double cx = r.x + r.c * sx * r.hx - r.s * sy * r.hy - px;
        const double cy = r.y + r.s * sx * r.hx + r.c * sy * r.hy - py;
        const double h = std::atan2(cy, cx);
        const double widen = std::atan2(0.02 * (r.hx + r.hy) + 0.05, std::hypot(cx, cy));
        consider(h - widen);
        consider(h + widen);
      }
    }
  }
  return Vector3d(dir_h * std::cos(best_h), dir_h * std::sin(best_h), dir.z()).normalized();
}

Vector3d OrcaPolicy::preferred_velocity(const sim::LocalView& v, const OrcaAirframeParams& ap) {
  const Vector3d to_goal = v.goal - v.pos;
  const double dist = to_goal.norm();
  if (dist < 1e-9) return Vector3d::Zero();
  // Goal direction blended with formation keeping; the formation term fades
  // out within about one slot offset of the final goal.
  const Vector3d to_slot = v.slot - v.pos;
  double gain = ap.formation_gain;
  if (v.final_target) gain *= std::min(1.0, dist / (v.offset.norm() + 1.0));
  Vector3d dir = to_goal / dist + gain * to_slot / std::max(1.0, to_slot.norm());
  dir = dir.norm() > 1e-9 ? Vector3d(dir.normalized()) : Vector3d(to_goal / dist);
  if (p_.detour) dir = detour_direction(v, ap, dir);
  double speed = cruise_speed(v, ap.cruise_speed_frac);
  if (v.final_target && ap.goal_approach_s > 0.0) speed = std::min(speed, dist / ap.goal_approach_s);
  return speed * dir;
}

void OrcaPolicy::add_obstacle_planes(const sim::LocalView& v, const OrcaAirframeParams& ap) {
  const double body = v.airframe->body_radius();
  const double tau = ap.obstacle_time_horizon_s;
  const double vmax = v.airframe->max_speed();
  const double head_on = p_.head_on_deg * sim::kDegToRad;
  for (const ObstaclePoint& op : obstacles_) {
    if (op.clearance > vmax * tau) continue;  // out of reach within tau_obs: inactive
    const geom::Obstacle& o = v.field->obstacle(op.id);
    const double pad = op.margin + body;
    // Vertical cylinder beside the UAV: the exact velocity obstacle of an
    // infinitely tall disc, computed in the horizontal plane.
    if (o.kind == geom::ShapeKind::kCylinder) {
      const geom::Cylinder& c = v.field->cylinders()[static_cast<size_t>(o.shape_index)];
      if (v.pos.z() > c.base.z() && v.pos.z() < c.base.z() + c.height) {
        const Vector3d rel_pos(c.base.x() - v.pos.x(), c.base.y() - v.pos.y(), 0.0);
        const Vector3d rel_vel(v.vel.x(), v.vel.y(), 0.0);
        planes_.push_back(orca_plane(rel_pos, rel_vel, v.vel, c.radius + pad, tau, 1.0, tau, head_on));
        continue;
      }
    }
    if (o.kind == geom::ShapeKind::kBox) {
      const geom::Box& b = v.field->boxes()[static_cast<size_t>(o.shape_index)];
      Plane bp;
      if (std::abs(v.pos.z() - b.center.z()) < b.half_extent.z() &&
          box_plane(b, pad, v.pos, v.vel, op.closest, op.clearance, tau, head_on, bp)) {
        planes_.push_back(bp);
        continue;
      }
    }
    if (o.kind == geom::ShapeKind::kSphere) {
      const geom::Sphere& s = v.field->spheres()[static_cast<size_t>(o.shape_index)];
      planes_.push_back(orca_plane(s.center - v.pos, v.vel, v.vel, s.radius + pad, tau, 1.0, tau, head_on));
      continue;
    }
    // Any other surface (and boxes from above or too close for legs): the
    // half-space at the closest point,
    // v . n >= -clearance / tau_obs with n the unit normal away from it.
    Vector3d n = v.pos - op.closest;
    const double len = n.norm();
    if (len < 1e-9) continue;
    n /= len;
    if (op.clearance + pad < 0.0) n = -n;  // inside the geometry: the surface normal flips
    Plane p;
    p.normal = n;
    p.point = -(op.clearance / tau) * n;
    planes_.push_back(p);
  }
  // The ground plane z = 0.
  const double h = v.pos.z() - body - p_.ground_clearance_m;
  if (h < vmax * tau) {
    Plane g;
    g.normal = Vector3d::UnitZ();
    g.point = Vector3d(0.0, 0.0, -h / tau);
    planes_.push_back(g);
  }
  // The airframe's climb and descent limits, so that the program does not
  // pick a way out the UAV cannot fly (multi-rotor: climb-rate command
  // limit; fixed-wing: flight-path angle limits at max speed).
  double up = 0.0, down = 0.0;
  if (v.airframe->type == sim::AirframeType::kMultirotor) {
    up = down = v.airframe->multirotor.max_climb_rate_mps;
  } else {
    const sim::FixedWingParams& fw = v.airframe->fixedwing;
    up = fw.max_speed_mps * std::sin(fw.max_climb_angle_rad);
    down = fw.max_speed_mps * std::sin(fw.max_descent_angle_rad);
  }
  if (up < vmax) planes_.push_back(Plane{Vector3d(0.0, 0.0, up), -Vector3d::UnitZ()});
  if (down < vmax) planes_.push_back(Plane{Vector3d(0.0, 0.0, -down), Vector3d::UnitZ()});
}

void OrcaPolicy::add_neighbour_planes(const sim::LocalView& v, const OrcaAirframeParams& ap) {
  const double radius = ap.neighbour_radius_m > 0.0 ? ap.neighbour_radius_m
                                                    : 3.0 * v.airframe->body_radius();
  const double tau = ap.time_horizon_s;
  const double reach = 2.0 * v.airframe->max_speed() * tau + radius;
  const double head_on = p_.head_on_deg * sim::kDegToRad;
  const double slow = p_.static_neighbour_frac * v.airframe->max_speed();
  // The formation centre of the current target, from the own goal slot.
  const Vector3d target = v.goal - v.offset;
  const double parked_sq = p_.parked_radius_m * p_.parked_radius_m;
  for (const sim::NeighbourInfo& n : v.neighbours) {
    if (n.rel_pos.squaredNorm() > reach * reach) continue;  // cannot meet within tau
    // Reciprocal half share, growing to the full avoidance for a neighbour
    // that hovers, and all of it for one parked at its final goal slot
    // (a UAV that has arrived holds its slot and does not avoid).
    const double nb_speed = (v.vel + n.rel_vel).norm();
    double share = slow > 0.0 ? 0.5 + 0.5 * std::max(0.0, 1.0 - nb_speed / slow) : 0.5;
    const auto id = static_cast<size_t>(n.id);
    if (v.final_target && id < v.formation_offsets.size() &&
        (v.pos + n.rel_pos - target - v.formation_offsets[id]).squaredNorm() < parked_sq) {
      share = 1.0;
    }
    // rel_vel of the view is neighbour - self; ORCA's is self - neighbour.
    planes_.push_back(orca_plane(n.rel_pos, -n.rel_vel, v.vel, radius, tau, share,
                                 spec_.decision_dt_s, head_on));
  }
}

Vector3d OrcaPolicy::min_speed_repair(const sim::LocalView& v, const Vector3d& vel,
                                      const Vector3d& preferred, size_t n_hard) const {
  const sim::FixedWingParams& fw = v.airframe->fixedwing;
  if (vel.head<2>().norm() >= fw.min_speed_mps - 1e-6) return vel;
  // The convex program answered with a speed the airframe cannot fly (most
  // often "stop"). Among headings at minimum airspeed (tightest turns), take
  // the one that violates the hard planes least, then the neighbour planes,
  // then is closest to preferred.
  constexpr int kHeadings = 36;
  const double s = fw.min_speed_mps;
  const double h0 = v.rpy.z();
  const double vmax = fw.max_speed_mps;
  Vector3d best = vel;
  double best_cost = std::numeric_limits<double>::infinity();
  for (int k = 0; k < kHeadings; ++k) {
    const double h = h0 + 2.0 * M_PI * k / kHeadings;
    const Vector3d c(s * std::cos(h), s * std::sin(h), vel.z());
    double hard = 0.0, soft = 0.0;
    for (size_t i = 0; i < planes_.size(); ++i) {
      const double viol = violation(planes_[i], c);
      if (i < n_hard) {
        hard = std::max(hard, viol);
      } else {
        soft = std::max(soft, viol);
      }
    }
    const double cost = 4.0 * hard + soft + 0.05 * (c - preferred).norm() / vmax;
    if (cost < best_cost) {
      best_cost = cost;
      best = c;
    }
  }
  return best;
}

void OrcaPolicy::act(const sim::Observation& obs, std::span<float>, std::span<float> action) {
  const sim::LocalView& v = obs.view;
  const sim::AirframeParams& af = *v.airframe;
  const bool fixedwing = af.type == sim::AirframeType::kFixedWing;
  const OrcaAirframeParams& ap = fixedwing ? p_.fixedwing : p_.multirotor;

  sensed_obstacle_points(v, obstacles_);
  const Vector3d preferred = preferred_velocity(v, ap);

  // Obstacle planes first (hard), then neighbours (soft in the fallback).
  planes_.clear();
  add_obstacle_planes(v, ap);
  const size_t n_hard = planes_.size();
  add_neighbour_planes(v, ap);
  OrcaLpResult r = solve_orca_lp(planes_, af.max_speed(), preferred, n_hard, lp_scratch_);
  if (fixedwing && p_.fixedwing_min_speed_repair) r.velocity = min_speed_repair(v, r.velocity, preferred, n_hard);
  last_vel_ = r.velocity;
  last_pref_ = preferred;
  last_feasible_ = r.feasible;
  last_hard_ = n_hard;

  // Multi-rotors turn their nose toward the way they fly.
  double yaw_rate = 0.0;
  if (!fixedwing && r.velocity.head<2>().norm() > 0.3) {
    const double err = std::remainder(std::atan2(r.velocity.y(), r.velocity.x()) - v.rpy.z(), 2 * M_PI);
    yaw_rate = p_.yaw_gain * err;
  }
  // For the fixed-wing this raises the speed to the minimum airspeed and
  // turns the heading change into a coordinated turn.
  sim::action_from_velocity(v, r.velocity, yaw_rate, action);
}

std::unique_ptr<sim::Policy> make_orca(const std::string& params_file) {
  OrcaParams p;
  load_params(params_file, [&](YamlMap& m) { p.read(m); });
  return std::make_unique<OrcaPolicy>(p);
}

}  // namespace coadm::planners
