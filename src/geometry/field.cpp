// The obstacle field: shapes on a uniform x-y grid, the queries the world and the sensors make.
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

namespace {

// Validation of user-supplied shapes.
void check_margin(double margin) {
  if (!(std::isfinite(margin) && margin >= 0.0)) {
    throw UserError("obstacle threat_margin must be finite and >= 0, got " +
                    std::to_string(margin));
  }
}

}  // namespace

int ObstacleField::add(const Cylinder& c, double threat_margin) {
  check_margin(threat_margin);
  if (!(finite(c.base) && std::isfinite(c.radius) && c.radius > 0.0 && std::isfinite(c.height) &&
        c.height > 0.0)) {
    throw UserError("cylinder needs a finite base and radius, height > 0");
  }
  Aabb b;
  b.lo = c.base - Vec3(c.radius, c.radius, 0.0);
  b.hi = c.base + Vec3(c.radius, c.radius, c.height);
  cylinders_.push_back(c);
  obstacles_.push_back(
      {ShapeKind::kCylinder, static_cast<int>(cylinders_.size()) - 1, threat_margin, b});
  built_ = false;
  return static_cast<int>(obstacles_.size()) - 1;
}

int ObstacleField::add(const Box& bx, double threat_margin) {
  check_margin(threat_margin);
  if (!(finite(bx.center) && finite(bx.half_extent) && (bx.half_extent.array() > 0.0).all() &&
        std::isfinite(bx.yaw))) {
    throw UserError("box needs a finite centre and yaw and half extents > 0");
  }
  const double c = std::abs(std::cos(bx.yaw)), s = std::abs(std::sin(bx.yaw));
  const Vec3& h = bx.half_extent;
  const Vec3 e(c * h.x() + s * h.y(), s * h.x() + c * h.y(), h.z());
  Aabb b;
  b.lo = bx.center - e;
  b.hi = bx.center + e;
  boxes_.push_back(bx);
  obstacles_.push_back({ShapeKind::kBox, static_cast<int>(boxes_.size()) - 1, threat_margin, b});
  built_ = false;
  return static_cast<int>(obstacles_.size()) - 1;
}

int ObstacleField::add(const Sphere& s, double threat_margin) {
  check_margin(threat_margin);
  if (!(finite(s.center) && std::isfinite(s.radius) && s.radius > 0.0)) {
    throw UserError("sphere needs a finite centre and radius > 0");
  }
  Aabb b;
  b.lo = s.center - Vec3::Constant(s.radius);
  b.hi = s.center + Vec3::Constant(s.radius);
  spheres_.push_back(s);
  obstacles_.push_back(
      {ShapeKind::kSphere, static_cast<int>(spheres_.size()) - 1, threat_margin, b});
  built_ = false;
  return static_cast<int>(obstacles_.size()) - 1;
}

int ObstacleField::add(TriangleMesh m, double threat_margin) {
  check_margin(threat_margin);
  if (m.triangles.empty()) throw UserError("triangle mesh has no triangles");
  for (const Vec3& v : m.vertices) {
    if (!finite(v)) throw UserError("triangle mesh has a non-finite vertex");
  }
  const int nv = static_cast<int>(m.vertices.size());
  Aabb b;
  for (const auto& t : m.triangles) {
    for (int k : t) {
      if (k < 0 || k >= nv) {
        throw UserError("triangle mesh index " + std::to_string(k) + " out of range (" +
                        std::to_string(nv) + " vertices)");
      }
      b.extend(m.vertices[static_cast<size_t>(k)]);
    }
  }
  m.bvh.clear();
  m.tri_order.clear();
  meshes_.push_back(std::move(m));
  obstacles_.push_back({ShapeKind::kMesh, static_cast<int>(meshes_.size()) - 1, threat_margin, b});
  built_ = false;
  return static_cast<int>(obstacles_.size()) - 1;
}

void ObstacleField::clear() {
  obstacles_.clear();
  cylinders_.clear();
  boxes_.clear();
  spheres_.clear();
  meshes_.clear();
  cell_start_.clear();
  cell_ids_.clear();
  obs_cells_.clear();
  box_cs_.clear();
  nx_ = ny_ = 0;
  built_ = false;
}

void ObstacleField::build(double cell_size) {
  if (!(std::isfinite(cell_size) && cell_size > 0.0)) {
    throw UserError("obstacle grid cell_size must be finite and > 0, got " +
                    std::to_string(cell_size));
  }
  for (TriangleMesh& m : meshes_) build_bvh(m);
  box_cs_.resize(boxes_.size());
  for (size_t i = 0; i < boxes_.size(); ++i) {
    box_cs_[i] = {std::cos(boxes_[i].yaw), std::sin(boxes_[i].yaw)};
  }

  cell_ = cell_size;
  cell_start_.clear();
  cell_ids_.clear();
  obs_cells_.clear();
  nx_ = ny_ = 0;
  gx0_ = gy0_ = 0.0;
  built_ = true;
  if (obstacles_.empty()) return;

  // Grid extent: the x-y union of all bounding boxes.
  Aabb all;
  for (const Obstacle& ob : obstacles_) all.extend(ob.bounds);
  gx0_ = all.lo.x();
  gy0_ = all.lo.y();
  const double wx = all.hi.x() - all.lo.x(), wy = all.hi.y() - all.lo.y();
  double fx, fy;
  for (;;) {
    fx = std::max(1.0, std::ceil(wx / cell_));
    fy = std::max(1.0, std::ceil(wy / cell_));
    if (fx * fy <= kMaxCells) break;
    cell_ *= 2.0;  // too many cells: coarsen
  }
  nx_ = static_cast<int>(fx);
  ny_ = static_cast<int>(fy);

  // CSR cell lists: count, prefix sum, fill (ids ascending within each cell).
  obs_cells_.resize(obstacles_.size());
  cell_start_.assign(static_cast<size_t>(nx_) * static_cast<size_t>(ny_) + 1, 0);
  for (size_t i = 0; i < obstacles_.size(); ++i) {
    const Aabb& b = obstacles_[i].bounds;
    auto& r = obs_cells_[i];
    cells_overlapping(b.lo.x(), b.lo.y(), b.hi.x(), b.hi.y(), r[0], r[1], r[2], r[3]);
    COADM_CHECK(r[0] <= r[2] && r[1] <= r[3], "obstacle outside its own grid");
    for (int iy = r[1]; iy <= r[3]; ++iy) {
      for (int ix = r[0]; ix <= r[2]; ++ix) ++cell_start_[static_cast<size_t>(iy * nx_ + ix) + 1];
    }
  }
  for (size_t c = 1; c < cell_start_.size(); ++c) cell_start_[c] += cell_start_[c - 1];
  cell_ids_.resize(static_cast<size_t>(cell_start_.back()));
  std::vector<int> fill(cell_start_.begin(), cell_start_.end() - 1);
  for (size_t i = 0; i < obstacles_.size(); ++i) {
    const auto& r = obs_cells_[i];
    for (int iy = r[1]; iy <= r[3]; ++iy) {
      for (int ix = r[0]; ix <= r[2]; ++ix) {
        cell_ids_[static_cast<size_t>(fill[static_cast<size_t>(iy * nx_ + ix)]++)] =
            static_cast<int>(i);
      }
    }
  }
}

void ObstacleField::cells_overlapping(double x0, double y0, double x1, double y1, int& ix0,
                                      int& iy0, int& ix1, int& iy1) const {
  const double gx1 = gx0_ + nx_ * cell_, gy1 = gy0_ + ny_ * cell_;
  // Empty range when the grid is empty or the region misses it (NaN included).
  if (nx_ == 0 || !(x1 >= gx0_ && x0 <= gx1 && y1 >= gy0_ && y0 <= gy1 && x0 <= x1 && y0 <= y1)) {
    ix0 = iy0 = 0;
    ix1 = iy1 = -1;
    return;
  }
  auto index = [this](double v, double g0, int n) {
    const double f = std::floor((v - g0) / cell_);
    return static_cast<int>(std::clamp(f, 0.0, static_cast<double>(n - 1)));
  };
  ix0 = index(x0, gx0_, nx_);
  ix1 = index(x1, gx0_, nx_);
  iy0 = index(y0, gy0_, ny_);
  iy1 = index(y1, gy0_, ny_);
}

template <class F>
void ObstacleField::visit_range(double x0, double y0, double x1, double y1, F&& f) const {
  COADM_CHECK(built_ || obstacles_.empty(), "ObstacleField::build() was not called");
  int qx0, qy0, qx1, qy1;
  cells_overlapping(x0, y0, x1, y1, qx0, qy0, qx1, qy1);
  for (int iy = qy0; iy <= qy1; ++iy) {
    for (int ix = qx0; ix <= qx1; ++ix) {
      const size_t c = static_cast<size_t>(iy * nx_ + ix);
      for (int k = cell_start_[c]; k < cell_start_[c + 1]; ++k) {
        const int id = cell_ids_[static_cast<size_t>(k)];
        // Each obstacle is visited only in the first cell (lowest x, then y)
        // shared by its cell range and the query range.
        const auto& r = obs_cells_[static_cast<size_t>(id)];
        if (std::max(r[0], qx0) != ix || std::max(r[1], qy0) != iy) continue;
        // A visitor returning bool stops the walk by returning false.
        if constexpr (std::is_same_v<decltype(f(id)), bool>) {
          if (!f(id)) return;
        } else {
          f(id);
        }
      }
    }
  }
}

double ObstacleField::distance(int i, const Vec3& p, Vec3* closest) const {
  const Obstacle& ob = obstacles_[static_cast<size_t>(i)];
  const size_t k = static_cast<size_t>(ob.shape_index);
  switch (ob.kind) {
    case ShapeKind::kCylinder:
      return distance_cylinder(cylinders_[k], p, closest);
    case ShapeKind::kBox:
      if (k < box_cs_.size())
        return distance_box_cs(boxes_[k], box_cs_[k][0], box_cs_[k][1], p, closest);
      return distance_box(boxes_[k], p, closest);
    case ShapeKind::kSphere:
      return distance_sphere(spheres_[k], p, closest);
    case ShapeKind::kMesh:
      return distance_mesh(meshes_[k], p, closest);
  }
  return kInf;
}

double ObstacleField::raycast(int i, const Vec3& o, const Vec3& d, double t_max) const {
  const Obstacle& ob = obstacles_[static_cast<size_t>(i)];
  const size_t k = static_cast<size_t>(ob.shape_index);
  switch (ob.kind) {
    case ShapeKind::kCylinder:
      return ray_cylinder(cylinders_[k], o, d, t_max);
    case ShapeKind::kBox:
      if (k < box_cs_.size())
        return ray_box_cs(boxes_[k], box_cs_[k][0], box_cs_[k][1], o, d, t_max);
      return ray_box(boxes_[k], o, d, t_max);
    case ShapeKind::kSphere:
      return ray_sphere(spheres_[k], o, d, t_max);
    case ShapeKind::kMesh:
      return ray_mesh(meshes_[k], o, d, t_max);
  }
  return kInf;
}

double ObstacleField::raycast_fast(int i, const Vec3& o, const Vec3& d, const Vec3& inv_d,
                                   double t_max) const {
  // Cheap AABB slab reject before the exact test.
  if (ray_aabb(obstacles_[static_cast<size_t>(i)].bounds, o, d, inv_d, t_max, kAabbPad) == kInf) {
    return kInf;
  }
  return raycast(i, o, d, t_max);
}

void ObstacleField::gather(const Vec3& p, double r, std::vector<int>& out) const {
  out.clear();
  if (!(r >= 0.0)) return;
  const double r2 = r * r;
  visit_range(p.x() - r, p.y() - r, p.x() + r, p.y() + r, [&](int id) {
    if (aabb_dist2_xy(obstacles_[static_cast<size_t>(id)].bounds, p) <= r2) out.push_back(id);
  });
}

Nearest ObstacleField::nearest(const Vec3& p, double max_dist) const {
  Nearest best;
  if (!(max_dist >= 0.0)) return best;
  double best_d = kInf;
  const double lim2 = max_dist * max_dist;
  visit_range(p.x() - max_dist, p.y() - max_dist, p.x() + max_dist, p.y() + max_dist, [&](int id) {
    // The AABB distance is a lower bound of the signed distance.
    const double b2 = aabb_dist2(obstacles_[static_cast<size_t>(id)].bounds, p);
    if (b2 > lim2 || cannot_beat(b2, best_d)) return;
    Vec3 q;
    const double dist = distance(id, p, &q);
    if (dist < best_d || (dist == best_d && id < best.obstacle)) {
      best_d = dist;
      best.distance = dist;
      best.obstacle = id;
      best.closest = q;
    }
  });
  if (best.obstacle >= 0 && best.distance > max_dist) return Nearest{};
  return best;
}

Nearest ObstacleField::nearest(const Vec3& p, std::span<const int> candidates) const {
  Nearest best;
  for (int id : candidates) {
    const double b2 = aabb_dist2(obstacles_[static_cast<size_t>(id)].bounds, p);
    if (cannot_beat(b2, best.distance)) continue;
    Vec3 q;
    const double dist = distance(id, p, &q);
    if (dist < best.distance || (dist == best.distance && id < best.obstacle)) {
      best.distance = dist;
      best.obstacle = id;
      best.closest = q;
    }
  }
  return best;
}

bool ObstacleField::in_contact(const Vec3& p, double r) const {
  if (!(r >= 0.0)) return false;
  bool hit = false;
  const double r2 = r * r;
  visit_range(p.x() - r, p.y() - r, p.x() + r, p.y() + r, [&](int id) {
    // Outside the AABB the distance is at least the AABB distance.
    const double b2 = aabb_dist2(obstacles_[static_cast<size_t>(id)].bounds, p);
    if (b2 > 0.0 && b2 >= r2) return true;
    hit = distance(id, p) < r;
    return !hit;
  });
  return hit;
}

RayHit ObstacleField::raycast(const Vec3& o, const Vec3& d, double t_max,
                              std::span<const int> candidates) const {
  RayHit best;
  if (!(t_max >= 0.0)) return best;
  const Vec3 inv_d = d.cwiseInverse();
  double limit = t_max;
  for (int id : candidates) {
    const double t = raycast_fast(id, o, d, inv_d, limit);
    if (t < best.t || (t == best.t && t != kInf && id < best.obstacle)) {
      best.t = limit = t;
      best.obstacle = id;
    }
  }
  return best;
}

RayHit ObstacleField::raycast(const Vec3& o, const Vec3& d, double t_max) const {
  COADM_CHECK(built_ || obstacles_.empty(), "ObstacleField::build() was not called");
  RayHit best;
  if (nx_ == 0 || !(t_max >= 0.0)) return best;
  // Clip the segment to the grid rectangle: every hit point lies inside it.
  const double gx1 = gx0_ + nx_ * cell_, gy1 = gy0_ + ny_ * cell_;
  double ta = 0.0, tb = t_max;
  if (!clip_slab(o.x(), d.x(), gx0_, gx1, ta, tb)) return best;
  if (!clip_slab(o.y(), d.y(), gy0_, gy1, ta, tb)) return best;
  if (ta > tb) return best;

  // 2-D DDA over the cells the segment crosses (Amanatides & Woo).
  auto clampi = [](double f, int n) {
    return static_cast<int>(std::clamp(f, 0.0, static_cast<double>(n - 1)));
  };
  int ix = clampi(std::floor((o.x() + d.x() * ta - gx0_) / cell_), nx_);
  int iy = clampi(std::floor((o.y() + d.y() * ta - gy0_) / cell_), ny_);
  const int sx = d.x() > 0.0 ? 1 : (d.x() < 0.0 ? -1 : 0);
  const int sy = d.y() > 0.0 ? 1 : (d.y() < 0.0 ? -1 : 0);
  const double dtx = sx != 0 ? cell_ / std::abs(d.x()) : kInf;
  const double dty = sy != 0 ? cell_ / std::abs(d.y()) : kInf;
  double tnx = sx > 0   ? (gx0_ + (ix + 1) * cell_ - o.x()) / d.x()
               : sx < 0 ? (gx0_ + ix * cell_ - o.x()) / d.x()
                        : kInf;
  double tny = sy > 0   ? (gy0_ + (iy + 1) * cell_ - o.y()) / d.y()
               : sy < 0 ? (gy0_ + iy * cell_ - o.y()) / d.y()
                        : kInf;
  const Vec3 inv_d = d.cwiseInverse();
  double limit = t_max;
  int px = -1, py = -1;  // previous cell (none yet)
  for (;;) {
    const size_t c = static_cast<size_t>(iy * nx_ + ix);
    for (int k = cell_start_[c]; k < cell_start_[c + 1]; ++k) {
      const int id = cell_ids_[static_cast<size_t>(k)];
      // The cells of a monotone DDA walk inside an obstacle's cell rectangle are
      // contiguous: skip obstacles already tested in the previous cell.
      const auto& r = obs_cells_[static_cast<size_t>(id)];
      if (px >= r[0] && px <= r[2] && py >= r[1] && py <= r[3]) continue;
      const double t = raycast_fast(id, o, d, inv_d, limit);
      if (t < best.t || (t == best.t && t != kInf && id < best.obstacle)) {
        best.t = limit = t;
        best.obstacle = id;
      }
    }
    const double t_exit = std::min({tnx, tny, tb});
    if (best.t <= t_exit || t_exit >= tb) break;
    px = ix;
    py = iy;
    if (tnx <= tny) {
      ix += sx;
      tnx += dtx;
    } else {
      iy += sy;
      tny += dty;
    }
    if (ix < 0 || ix >= nx_ || iy < 0 || iy >= ny_) break;
  }
  return best;
}

}  // namespace coadm::geom
