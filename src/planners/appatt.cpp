#include "planners/appatt.hpp"

#include <algorithm>
#include <array>
#include <cmath>

#include "planners/common.hpp"
#include "sim/actions.hpp"

namespace coadm::planners {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr int kMaxGroup = 16;                    // upper bound of AppattParams::max_group
constexpr double kMaxTangentAngle = 0.9 * M_PI;  // a side that turns further back is refused
constexpr int kLookAheadSteps = 8;               // look-ahead drawn in by 1/8 steps

double cross(const Vector2d& u, const Vector2d& w) {
  return u.x() * w.y() - u.y() * w.x();
}

// The ellipse of the first entry along a -> b among those not containing a
// and not in skip[0..n_skip); -1 when the segment is free.
int first_blocker(std::span<const Ellipse> ellipses, const Vector2d& a, const Vector2d& b,
                  const int* skip = nullptr, int n_skip = 0) {
  int best = -1;
  double best_t = kInf;
  for (int i = 0; i < static_cast<int>(ellipses.size()); ++i) {
    if (std::find(skip, skip + n_skip, i) != skip + n_skip) continue;
    const Ellipse& e = ellipses[static_cast<size_t>(i)];
    if (e.contains(a)) continue;
    const double t = segment_ellipse_entry(e, a, b);
    if (t < best_t) {
      best_t = t;
      best = i;
    }
  }
  return best;
}

// The pushed tangent point on one side (+1 left, -1 right, seen from cur
// toward the goal) of the obstacle group that starts with ellipse `first`:
// the member tangent turning furthest to that side is the group's tangent
// (every member then lies on the inner side of its line). An ellipse that
// blocks the segment to it joins the group, and the tangent is taken again.
// length estimates the way round that side: cur -> the intersection of the
// group's tangents from cur and from the goal on that side -> goal (the
// tangent intersection), or cur -> tangent point -> goal when they do not meet.
bool side_tangent(std::span<const Ellipse> ellipses, const Vector2d& cur, const Vector2d& goal,
                  int first, int side, const TangentPlanParams& p, Vector2d& out, double& length) {
  std::array<int, kMaxGroup> group{};
  int n_group = 1;
  group[0] = first;
  Vector2d ref = goal - cur;
  if (ref.squaredNorm() < 1e-18) ref = ellipses[static_cast<size_t>(first)].center - cur;
  const int max_group = std::clamp(p.max_group, 1, kMaxGroup);
  // Tangent to the ellipse scaled by s (less when the point is already that close).
  auto scale_from = [&](const Ellipse& e, const Vector2d& q) {
    return std::min(1.0 + p.push_frac, 0.5 * (1.0 + e.level(q)));
  };
  Vector2d pushed = cur;
  while (true) {
    double best_angle = -kInf;
    for (int g = 0; g < n_group; ++g) {
      const Ellipse& e = ellipses[static_cast<size_t>(group[static_cast<size_t>(g)])];
      const double s = scale_from(e, cur);
      Vector2d left, right;
      if (!ellipse_tangent_points(e.scaled(s), cur, left, right)) return false;
      const Vector2d t = side > 0 ? left : right;
      const Vector2d d = t - cur;
      const double angle = side * std::atan2(cross(ref, d), ref.dot(d));
      if (angle > best_angle) {
        best_angle = angle;
        pushed = e.center + s * (t - e.center);  // radially out to level s^2
      }
    }
    if (best_angle > kMaxTangentAngle) return false;
    const int blocker = first_blocker(ellipses, cur, pushed, group.data(), n_group);
    if (blocker < 0) break;
    if (n_group == max_group) return false;
    group[static_cast<size_t>(n_group++)] = blocker;
  }
  out = pushed;
  length = (pushed - cur).norm() + (goal - pushed).norm();

  // The group's tangent from the goal on the same side: seen from the goal
  // looking back (-ref), that side turns the other way.
  double best_goal = -kInf;
  Vector2d tg = goal;
  for (int g = 0; g < n_group; ++g) {
    const Ellipse& e = ellipses[static_cast<size_t>(group[static_cast<size_t>(g)])];
    Vector2d left, right;
    if (!ellipse_tangent_points(e.scaled(scale_from(e, goal)), goal, left, right)) return true;
    for (const Vector2d& t : {left, right}) {
      const Vector2d d = t - goal;
      const double angle = -side * std::atan2(cross(-ref, d), -ref.dot(d));
      if (angle > best_goal) {
        best_goal = angle;
        tg = t;
      }
    }
  }
  // Tangent intersection: cur + alpha u1 = goal + beta u2 with alpha, beta > 0.
  const Vector2d u1 = pushed - cur, u2 = tg - goal, w = goal - cur;
  const double det = cross(u1, u2);
  if (std::abs(det) < 1e-12 * u1.norm() * u2.norm()) return true;
  const double alpha = cross(w, u2) / det, beta = cross(w, u1) / det;
  if (alpha > 0.0 && beta > 0.0) length = std::max(length, alpha * u1.norm() + beta * u2.norm());
  return true;
}

// The side (+1 left, -1 right of the line cur -> centre) on which a previous
// polyline passes ellipse e; 0 when it passes far from e or (nearly) through
// its centre, i.e. it was planned without e.
int previous_side(std::span<const Vector2d> previous, const Vector2d& cur, const Ellipse& e) {
  if (previous.size() < 2) return 0;
  double best_d2 = kInf;
  Vector2d closest = e.center;
  for (size_t i = 0; i + 1 < previous.size(); ++i) {
    const Vector2d ab = previous[i + 1] - previous[i];
    const double len2 = ab.squaredNorm();
    const double t =
        len2 > 1e-18 ? std::clamp((e.center - previous[i]).dot(ab) / len2, 0.0, 1.0) : 0.0;
    const Vector2d q = previous[i] + t * ab;
    const double d2 = (q - e.center).squaredNorm();
    if (d2 < best_d2) {
      best_d2 = d2;
      closest = q;
    }
  }
  const double r_max = std::max(e.a, e.b), r_min = std::min(e.a, e.b);
  if (best_d2 > 4.0 * r_max * r_max) return 0;
  const Vector2d axis = e.center - cur;
  const double len = axis.norm();
  if (len < 1e-9) return 0;
  const double offset =
      cross(axis, closest - cur) / len;  // signed distance from the line cur -> centre
  if (std::abs(offset) < 0.1 * r_min) return 0;
  return offset > 0 ? +1 : -1;
}

// One obstacle of the local map -> its keep-out ellipse at the flight
// band [z_lo, z_hi], inflated by threat margin + extra; false when the
// obstacle is wholly above or below the band.
bool obstacle_ellipse(const geom::ObstacleField& field, int id, double z_lo, double z_hi,
                      double extra, Ellipse& out) {
  const geom::Obstacle& ob = field.obstacle(id);
  const double infl = ob.threat_margin + extra;
  const size_t k = static_cast<size_t>(ob.shape_index);
  auto outside_band = [&](double lo, double hi) { return lo - infl > z_hi || hi + infl < z_lo; };
  switch (ob.kind) {
    case geom::ShapeKind::kCylinder: {
      const geom::Cylinder& c = field.cylinders()[k];
      if (outside_band(c.base.z(), c.base.z() + c.height)) return false;
      out = Ellipse::circle(c.base.head<2>(), c.radius + infl);
      return true;
    }
    case geom::ShapeKind::kSphere: {
      // Cross section of the inflated sphere nearest to its centre within the band.
      const geom::Sphere& s = field.spheres()[k];
      const double dz = std::max({0.0, z_lo - s.center.z(), s.center.z() - z_hi});
      const double r = s.radius + infl;
      if (dz >= r) return false;
      out = Ellipse::circle(s.center.head<2>(), std::sqrt(r * r - dz * dz));
      return true;
    }
    case geom::ShapeKind::kBox: {
      // Ellipse enclosing the inflated rectangle: semi-axes sqrt(2) x half sizes.
      const geom::Box& b = field.boxes()[k];
      if (outside_band(b.center.z() - b.half_extent.z(), b.center.z() + b.half_extent.z()))
        return false;
      out = Ellipse::make(b.center.head<2>(), M_SQRT2 * (b.half_extent.x() + infl),
                          M_SQRT2 * (b.half_extent.y() + infl), b.yaw);
      return true;
    }
    case geom::ShapeKind::kMesh: {
      // Its bounding box, as for boxes.
      const geom::Aabb& bb = ob.bounds;
      if (outside_band(bb.lo.z(), bb.hi.z())) return false;
      const Eigen::Vector3d half = 0.5 * (bb.hi - bb.lo);
      out = Ellipse::make(0.5 * (bb.lo + bb.hi).head<2>(), M_SQRT2 * (half.x() + infl),
                          M_SQRT2 * (half.y() + infl));
      return true;
    }
  }
  return false;
}

// Distance between the UAV's own formation slot and the nearest other slot
// [m]; fallback when the view carries no formation.
double formation_spacing(const sim::LocalView& v, double fallback) {
  double best = kInf;
  const size_t me = static_cast<size_t>(v.uav);
  if (me >= v.formation_offsets.size()) return fallback;
  for (size_t j = 0; j < v.formation_offsets.size(); ++j) {
    if (j != me) best = std::min(best, (v.formation_offsets[j] - v.formation_offsets[me]).norm());
  }
  return std::isfinite(best) && best > 1e-6 ? best : fallback;
}

// Projects p onto the sampled path, searching forward from the last progress
// over `window` metres of arc; updates progress, returns the arc length there
// and the distance to the path in *dist.
double project(AppattPolicy::UavPlan& pl, const Vector2d& p, double window, double* dist) {
  const size_t n = pl.path.size();
  if (n < 2) {
    *dist = n == 1 ? (pl.path[0] - p).norm() : 0.0;
    return 0.0;
  }
  const double s_max = pl.arc[pl.progress] + window;
  double best_d2 = kInf, best_s = pl.arc[pl.progress];
  size_t best_i = pl.progress;
  for (size_t i = pl.progress; i + 1 < n && pl.arc[i] <= s_max; ++i) {
    const Vector2d ab = pl.path[i + 1] - pl.path[i];
    const double len2 = ab.squaredNorm();
    const double t = len2 > 1e-18 ? std::clamp((p - pl.path[i]).dot(ab) / len2, 0.0, 1.0) : 0.0;
    const double d2 = (pl.path[i] + t * ab - p).squaredNorm();
    if (d2 < best_d2) {
      best_d2 = d2;
      best_i = i;
      best_s = pl.arc[i] + t * (pl.arc[i + 1] - pl.arc[i]);
    }
  }
  pl.progress = best_i;
  *dist = std::sqrt(best_d2);
  return best_s;
}

// The path point at arc length s (clamped to the ends), searching from progress.
Vector2d point_at(const AppattPolicy::UavPlan& pl, double s) {
  const size_t n = pl.path.size();
  if (s >= pl.arc.back()) return pl.path.back();
  size_t i = std::min(pl.progress, n - 1);
  while (i + 1 < n && pl.arc[i + 1] < s) ++i;
  if (i + 1 >= n) return pl.path.back();
  const double len = pl.arc[i + 1] - pl.arc[i];
  const double t = len > 1e-12 ? std::clamp((s - pl.arc[i]) / len, 0.0, 1.0) : 0.0;
  return pl.path[i] + t * (pl.path[i + 1] - pl.path[i]);
}

}  // namespace

// ---- Ellipse ------------------------------------------------------------------

Ellipse Ellipse::make(const Vector2d& center, double a, double b, double angle_rad) {
  Ellipse e;
  e.center = center;
  e.a = a;
  e.b = b;
  e.cos_angle = std::cos(angle_rad);
  e.sin_angle = std::sin(angle_rad);
  return e;
}

Vector2d Ellipse::to_unit(const Vector2d& p) const {
  const Vector2d d = p - center;
  return {(cos_angle * d.x() + sin_angle * d.y()) / a,
          (-sin_angle * d.x() + cos_angle * d.y()) / b};
}

Vector2d Ellipse::from_unit(const Vector2d& u) const {
  const double lx = a * u.x(), ly = b * u.y();
  return center + Vector2d(cos_angle * lx - sin_angle * ly, sin_angle * lx + cos_angle * ly);
}

Ellipse Ellipse::scaled(double s) const {
  Ellipse e = *this;
  e.a *= s;
  e.b *= s;
  return e;
}

Vector2d Ellipse::gradient(const Vector2d& p) const {
  // grad of |to_unit(p)|^2 = 2 R diag(1/a^2, 1/b^2) R^T (p - c), up to the factor 2.
  const Vector2d d = p - center;
  const double lx = (cos_angle * d.x() + sin_angle * d.y()) / (a * a);
  const double ly = (-sin_angle * d.x() + cos_angle * d.y()) / (b * b);
  return {cos_angle * lx - sin_angle * ly, sin_angle * lx + cos_angle * ly};
}

bool ellipse_tangent_points(const Ellipse& e, const Vector2d& p, Vector2d& left, Vector2d& right) {
  // In unit coordinates the tangent points from u (|u| = d > 1) to the unit
  // circle are u / d^2 -+ sqrt(d^2 - 1) / d^2 perp(u); the affine map back
  // keeps tangency and orientation (-perp is on the left of u -> centre).
  const Vector2d u = e.to_unit(p);
  const double d2 = u.squaredNorm();
  if (!(d2 > 1.0 + 1e-12)) return false;
  const Vector2d perp(-u.y(), u.x());
  const Vector2d base = u / d2, side = perp * (std::sqrt(d2 - 1.0) / d2);
  left = e.from_unit(base - side);
  right = e.from_unit(base + side);
  return true;
}

double segment_ellipse_entry(const Ellipse& e, const Vector2d& p, const Vector2d& q) {
  // Quick reject by the bounding circle.
  const double r = std::max(e.a, e.b);
  const Vector2d pq = q - p, pc = e.center - p;
  const double len2 = pq.squaredNorm();
  const double tc = len2 > 1e-18 ? std::clamp(pc.dot(pq) / len2, 0.0, 1.0) : 0.0;
  if ((pc - tc * pq).squaredNorm() >= r * r) return kInf;
  // |u + t w|^2 = 1 in unit coordinates.
  const Vector2d u = e.to_unit(p), w = e.to_unit(q) - u;
  const double c = u.squaredNorm() - 1.0;
  if (c < 0.0) return 0.0;
  const double a = w.squaredNorm(), b = u.dot(w);
  if (a < 1e-18) return kInf;
  const double disc = b * b - a * c;
  if (disc <= 0.0) return kInf;
  const double t0 = (-b - std::sqrt(disc)) / a;
  return t0 >= 0.0 && t0 <= 1.0 ? t0 : kInf;
}

// ---- Tangent path ---------------------------------------------------------------

bool plan_tangent_path(const Vector2d& start, const Vector2d& goal,
                       std::span<const Ellipse> ellipses, const TangentPlanParams& p,
                       std::vector<Vector2d>& out, const TangentPlanHint& hint) {
  out.clear();
  out.push_back(start);
  Vector2d cur = start;
  const double speed = hint.velocity.norm();
  for (int k = 0;; ++k) {
    // Head straight for the target while the segment is free.
    const int first = first_blocker(ellipses, cur, goal);
    if (first < 0) {
      out.push_back(goal);
      return true;
    }
    if (k >= p.max_expansions) break;
    // Target guidance: of the two sides, the shorter cur -> tangent -> goal
    // (plus the hint's turn and side-switch costs).
    const Ellipse& blocking = ellipses[static_cast<size_t>(first)];
    const int kept = previous_side(hint.previous, cur, blocking);
    const double revisit_m = std::max(p.push_frac * std::min(blocking.a, blocking.b), 1e-3);
    Vector2d best = cur;
    double best_cost = kInf;
    for (int side : {+1, -1}) {
      Vector2d t;
      double cost = 0.0;
      if (!side_tangent(ellipses, cur, goal, first, side, p, t, cost)) continue;
      // No way back to an earlier waypoint: the chain would cycle in a pocket
      // between ellipses instead of going round the pocket.
      if (std::any_of(out.begin(), out.end() - 1,
                      [&](const Vector2d& q) { return (q - t).norm() < revisit_m; })) {
        continue;
      }
      if (kept != 0 && side != kept) cost += p.switch_cost_m;
      if (k == 0 && speed > 1e-6) {
        const Vector2d d = t - cur;
        cost += p.turn_cost_s * speed *
                std::abs(std::atan2(cross(hint.velocity, d), hint.velocity.dot(d)));
      }
      if (cost < best_cost) {
        best_cost = cost;
        best = t;
      }
    }
    if (!std::isfinite(best_cost)) break;
    out.push_back(best);
    cur = best;
  }
  out.push_back(goal);
  return false;
}

std::vector<Vector2d> plan_tangent_path(const Vector2d& start, const Vector2d& goal,
                                        std::span<const Ellipse> ellipses,
                                        const TangentPlanParams& p, const TangentPlanHint& hint) {
  std::vector<Vector2d> out;
  plan_tangent_path(start, goal, ellipses, p, out, hint);
  return out;
}

void shrink_to_exclude(std::span<Ellipse> ellipses, const Vector2d& p, const Vector2d& q,
                       double keep) {
  for (Ellipse& e : ellipses) {
    const double level = std::min(e.level(p), e.level(q));
    if (level < 1.0) e = e.scaled(keep * level);
  }
}

// ---- B-spline -------------------------------------------------------------------

void sample_bspline(std::span<const Vector2d> control, int samples_per_span,
                    std::vector<Vector2d>& out) {
  out.clear();
  const int n = static_cast<int>(control.size());
  if (n == 0) return;
  if (n == 1) {
    out.push_back(control[0]);
    return;
  }
  const int spp = std::max(1, samples_per_span);
  // Extended polygon with tripled end points: ext[j] = control[clamp(j - 2)], n + 4 points, n + 1
  // spans.
  auto ext = [&](int j) -> const Vector2d& {
    return control[static_cast<size_t>(std::clamp(j - 2, 0, n - 1))];
  };
  for (int k = 0; k <= n; ++k) {
    const Vector2d &p0 = ext(k), &p1 = ext(k + 1), &p2 = ext(k + 2), &p3 = ext(k + 3);
    for (int i = 0; i < spp; ++i) {
      // Uniform cubic B-spline basis.
      const double u = static_cast<double>(i) / spp, u2 = u * u, u3 = u2 * u;
      const double b0 = (1.0 - u) * (1.0 - u) * (1.0 - u) / 6.0;
      const double b1 = (3.0 * u3 - 6.0 * u2 + 4.0) / 6.0;
      const double b2 = (-3.0 * u3 + 3.0 * u2 + 3.0 * u + 1.0) / 6.0;
      const double b3 = u3 / 6.0;
      out.push_back(b0 * p0 + b1 * p1 + b2 * p2 + b3 * p3);
    }
  }
  out.push_back(control.back());
}

std::vector<Vector2d> sample_bspline(std::span<const Vector2d> control, int samples_per_span) {
  std::vector<Vector2d> out;
  sample_bspline(control, samples_per_span, out);
  return out;
}

// ---- Parameters -----------------------------------------------------------------

void AppattParams::read(YamlMap& m) {
  m.get("inflation_margin_m", inflation_margin_m, NonNegative{});
  m.get("turn_allowance", turn_allowance, NonNegative{});
  m.get("tangent_push", tangent_push, Range{1e-3, 1.0});
  m.get("max_expansions", max_expansions, Range{0, 64});
  m.get("max_group", max_group, Range{1, kMaxGroup});
  m.get("turn_cost", turn_cost, NonNegative{});
  m.get("switch_cost_s", switch_cost_s, NonNegative{});
  m.get("control_spacing_s", control_spacing_s, Positive{});
  m.get("spline_samples", spline_samples, Range{1, 64});
  m.get("horizon_ranges", horizon_ranges, Positive{});
  m.get("look_ahead_s", look_ahead_s, Positive{});
  m.get("cruise_frac", cruise_frac, Range{0.05, 1.0});
  m.get("turn_slowdown", turn_slowdown, NonNegative{});
  m.get("arrive_gain", arrive_gain, Positive{});
  m.get("altitude_gain", altitude_gain, NonNegative{});
  m.get("yaw_gain", yaw_gain, NonNegative{});
  m.get("replan_period", replan_period, Range{1, 1e9});
  m.get("replan_deviation_s", replan_deviation_s, Positive{});
  m.get("separation_frac", separation_frac, NonNegative{});
  m.get("separation_gain", separation_gain, NonNegative{});
  m.get("separation_horizon_s", separation_horizon_s, NonNegative{});
  m.get("keep_out_gain", keep_out_gain, NonNegative{});
}

TangentPlanParams AppattParams::tangent(const sim::AirframeParams& af, double cruise) const {
  const double turn_time_s = af.type == sim::AirframeType::kFixedWing
                                 ? 1.0 / af.fixedwing.max_turn_rate_rps
                                 : 1.0 / af.multirotor.k_vel;
  TangentPlanParams t;
  t.max_expansions = max_expansions;
  t.push_frac = tangent_push;
  t.max_group = max_group;
  t.turn_cost_s = turn_cost * turn_time_s;
  t.switch_cost_m = switch_cost_s * cruise;
  return t;
}

// ---- Policy ---------------------------------------------------------------------

void AppattPolicy::configure(const sim::PolicySpec& spec) {
  Policy::configure(spec);
  plans_.resize(static_cast<size_t>(std::max(spec.n_uav, 0)));
  for (UavPlan& pl : plans_) pl.valid = false;
}

void AppattPolicy::reset(int uav, std::span<float> recurrent) {
  Policy::reset(uav, recurrent);
  if (uav < 0 || static_cast<size_t>(uav) >= plans_.size()) return;
  UavPlan& pl = plans_[static_cast<size_t>(uav)];
  pl.polyline.clear();
  pl.previous.clear();
  pl.control.clear();
  pl.path.clear();
  pl.arc.clear();
  pl.valid = false;
  pl.reaches_goal = false;
  pl.age = 0;
  pl.progress = 0;
}

int64_t AppattPolicy::replans() const {
  int64_t n = 0;
  for (const UavPlan& pl : plans_) n += pl.replans;
  return n;
}

bool AppattPolicy::remaining_blocked(const UavPlan& pl) const {
  // Control segments whose spans the UAV has not passed yet (span k is shaped
  // by control points k - 2 .. k + 1).
  const size_t span = pl.progress / static_cast<size_t>(std::max(1, p_.spline_samples));
  for (size_t i = span >= 2 ? span - 2 : 0; i + 1 < pl.control.size(); ++i) {
    for (const Ellipse& e : pl.ellipses) {
      if (segment_hits_ellipse(e, pl.control[i], pl.control[i + 1])) return true;
    }
  }
  return false;
}

void AppattPolicy::replan(const sim::LocalView& v, UavPlan& pl) const {
  const Vector2d start = v.pos.head<2>(), goal = v.goal.head<2>();
  const double cruise = cruise_speed(v, p_.cruise_frac);
  // The last plan (for the same goal) biases the side choice toward itself.
  std::swap(pl.previous, pl.polyline);
  if (!pl.valid || (pl.goal - v.goal).squaredNorm() > 1e-12) pl.previous.clear();
  TangentPlanHint hint;
  hint.velocity = v.vel.head<2>();
  hint.previous = pl.previous;
  plan_tangent_path(start, goal, pl.ellipses, p_.tangent(*v.airframe, cruise), pl.polyline, hint);

  // Control polygon: the polyline up to the horizon, no two points further apart than the spacing.
  const double spacing = p_.control_spacing_s * cruise;
  const double horizon =
      p_.horizon_ranges * (v.sensing_range > 0 ? v.sensing_range : 20.0 * cruise);
  pl.control.clear();
  pl.control.push_back(start);
  pl.reaches_goal = true;
  double s = 0.0;
  for (size_t i = 0; i + 1 < pl.polyline.size(); ++i) {
    const Vector2d a = pl.polyline[i];
    Vector2d b = pl.polyline[i + 1];
    double len = (b - a).norm();
    if (len < 1e-9) continue;
    if (s + len > horizon) {
      b = a + (horizon - s) / len * (b - a);
      len = horizon - s;
      pl.reaches_goal = false;
    }
    const int pieces = std::max(1, static_cast<int>(std::ceil(len / spacing)));
    for (int j = 1; j <= pieces; ++j)
      pl.control.push_back(a + (static_cast<double>(j) / pieces) * (b - a));
    s += len;
    if (!pl.reaches_goal) break;
  }

  // Smooth and index by arc length.
  sample_bspline(pl.control, p_.spline_samples, pl.path);
  pl.arc.resize(pl.path.size());
  double acc = 0.0;
  for (size_t i = 0; i < pl.path.size(); ++i) {
    if (i > 0) acc += (pl.path[i] - pl.path[i - 1]).norm();
    pl.arc[i] = acc;
  }
  pl.goal = v.goal;
  pl.valid = true;
  pl.age = 0;
  pl.progress = 0;
  ++pl.replans;
}

void AppattPolicy::act(const sim::Observation& obs, std::span<float>, std::span<float> action) {
  const sim::LocalView& v = obs.view;
  const sim::AirframeParams& af = *v.airframe;
  const bool fixedwing = af.type == sim::AirframeType::kFixedWing;
  if (static_cast<size_t>(v.uav) >= plans_.size()) plans_.resize(static_cast<size_t>(v.uav) + 1);
  UavPlan& pl = plans_[static_cast<size_t>(v.uav)];

  const double vmax = af.max_speed();
  const double cruise = cruise_speed(v, p_.cruise_frac);
  const double look = p_.look_ahead_s * cruise;
  const Vector2d pos = v.pos.head<2>(), goal = v.goal.head<2>();

  // Local map: sensed obstacles as ellipses in the flight band, fitted so
  // that neither the UAV nor its goal lies inside one.
  double extra = af.body_radius() + p_.inflation_margin_m;
  if (fixedwing) extra += p_.turn_allowance * cruise / af.fixedwing.max_turn_rate_rps;
  const double z_lo = std::min(v.pos.z(), v.goal.z()), z_hi = std::max(v.pos.z(), v.goal.z());
  pl.ellipses.clear();
  for (int id : v.sensed_obstacles) {
    Ellipse e;
    if (obstacle_ellipse(*v.field, id, z_lo, z_hi, extra, e)) pl.ellipses.push_back(e);
  }
  // Keep-out: the inflated zones the UAV is inside (outward normal, depth).
  std::array<std::pair<Vector2d, double>, 4> keep_out;
  size_t n_keep_out = 0;
  for (const Ellipse& e : pl.ellipses) {
    const double level = e.level(pos);
    if (level < 1.0 && n_keep_out < keep_out.size()) {
      const Vector2d n = e.gradient(pos);
      if (n.squaredNorm() > 1e-18) keep_out[n_keep_out++] = {n.normalized(), 1.0 - level};
    }
  }
  shrink_to_exclude(pl.ellipses, pos, goal);

  // Replan on schedule, on a new goal, when drifted off or near the end of a
  // truncated path, or when the remaining path is blocked.
  const double window = 2.0 * look + p_.replan_deviation_s * cruise;
  double s = 0.0, off_path = 0.0;
  bool need = !pl.valid || pl.age >= p_.replan_period || (pl.goal - v.goal).squaredNorm() > 1e-12;
  if (!need) {
    s = project(pl, pos, window, &off_path);
    need = off_path > p_.replan_deviation_s * cruise ||
           (!pl.reaches_goal && pl.arc.back() - s < 2.0 * look) || remaining_blocked(pl);
  }
  if (need) {
    replan(v, pl);
    s = project(pl, pos, window, &off_path);
  }
  ++pl.age;

  // Pure pursuit of the look-ahead point (the goal itself once within reach),
  // drawn in until the chord to it is free: a long look-ahead would cut the
  // corner at a tangent point into the obstacle.
  const double to_goal = (v.goal - v.pos).norm();
  Vector2d target = pl.reaches_goal && pl.arc.back() - s <= look ? goal : point_at(pl, s + look);
  for (int k = 1; k < kLookAheadSteps && first_blocker(pl.ellipses, pos, target) >= 0; ++k) {
    target = point_at(pl, s + look * (1.0 - static_cast<double>(k) / kLookAheadSteps));
  }
  Vector2d dir = target - pos;
  if (dir.squaredNorm() < 1e-12) dir = goal - pos;
  const double dn = dir.norm();
  // Slower in turns (the velocity loops lag), multi-rotors also near the goal.
  double speed = cruise;
  const Vector2d vel_xy = v.vel.head<2>();
  if (dn > 1e-9 && vel_xy.norm() > 1e-3) {
    const double cos_turn = vel_xy.dot(dir) / (vel_xy.norm() * dn);
    speed *= std::max(0.4, 1.0 - p_.turn_slowdown * (1.0 - cos_turn));
  }
  if (!fixedwing) speed = std::min(speed, p_.arrive_gain * to_goal);
  Eigen::Vector3d vel = Eigen::Vector3d::Zero();
  if (dn > 1e-9) vel.head<2>() = speed / dn * dir;
  const double vz_max = fixedwing ? cruise * std::sin(af.fixedwing.max_climb_angle_rad)
                                  : af.multirotor.max_climb_rate_mps;
  vel.z() = std::clamp(p_.altitude_gain * (v.goal.z() - v.pos.z()), -vz_max, vz_max);

  // Neighbour separation: push away from each neighbour's predicted closest
  // approach that comes within separation_frac of the formation spacing.
  const double body = af.body_radius();
  const double d_sep = p_.separation_frac * formation_spacing(v, look);
  if (d_sep > 0.0) {
    for (const sim::NeighbourInfo& nb : v.neighbours) {
      const double w2 = nb.rel_vel.squaredNorm();
      const double tc =
          w2 > 1e-9 ? std::clamp(-nb.rel_pos.dot(nb.rel_vel) / w2, 0.0, p_.separation_horizon_s)
                    : 0.0;
      const Eigen::Vector3d r = nb.rel_pos + tc * nb.rel_vel;
      const double rn = r.norm();
      const double gap = rn - 2.0 * body;
      if (gap >= d_sep || rn < 1e-9) continue;
      vel -= p_.separation_gain * cruise * (1.0 - std::max(gap, 0.0) / d_sep) * r / rn;
    }
  }
  // Inside an inflated zone: no velocity further in, and a push out with the depth.
  for (size_t k = 0; k < n_keep_out; ++k) {
    const auto& [n, depth] = keep_out[k];
    const double inward = std::min(0.0, vel.head<2>().dot(n));
    vel.head<2>() += (p_.keep_out_gain * cruise * depth - inward) * n;
  }
  if (vel.norm() > vmax) vel *= vmax / vel.norm();

  double yaw_rate = 0.0;
  if (!fixedwing && vel.head<2>().norm() > 0.3) {
    yaw_rate = p_.yaw_gain * std::remainder(std::atan2(vel.y(), vel.x()) - v.rpy.z(), 2.0 * M_PI);
  }
  sim::action_from_velocity(v, vel, yaw_rate, action);
}

std::unique_ptr<sim::Policy> make_appatt(const std::string& params_file) {
  AppattParams p;
  load_params(params_file, [&](YamlMap& m) { p.read(m); });
  return std::make_unique<AppattPolicy>(p);
}

}  // namespace coadm::planners
