// Internal to the geometry library: the constants and small inline
// helpers its three files share (shapes.cpp, mesh.cpp, field.cpp).
#pragma once

#include <algorithm>
#include <cmath>
#include <limits>
#include <utility>

#include "geometry/geometry.hpp"

namespace coadm::geom::internal {

constexpr double kInf = std::numeric_limits<double>::infinity();
// Barycentric slack so a ray through a shared mesh edge hits one of the two triangles.
constexpr double kBaryEps = 1e-9;
// Pad of the AABB early reject so that roundoff never rejects a grazing exact hit [m].
constexpr double kAabbPad = 1e-9;
// Largest number of grid cells; the cell size grows to stay below it.
constexpr double kMaxCells = 4.0 * 1024 * 1024;
// Mesh BVH leaves hold at most this many triangles.
constexpr int kLeafSize = 4;
// Depth bound of the BVH traversal stack (median split: depth ~ log2(n / 4)).
constexpr int kStackSize = 64;

inline bool finite(const Vec3& v) {
  return v.allFinite();
}

// Entry/exit of the ray with the slab lo <= o + t d <= hi along one axis;
// false when the ray is parallel to the slab and outside it.
inline bool clip_slab(double o, double d, double lo, double hi, double& tn, double& tf) {
  if (d == 0.0) return o >= lo && o <= hi;
  const double inv = 1.0 / d;
  double t0 = (lo - o) * inv, t1 = (hi - o) * inv;
  if (t0 > t1) std::swap(t0, t1);
  tn = std::max(tn, t0);
  tf = std::min(tf, t1);
  return true;
}

// First t in [0, t_max] of the interval [tn, tf], or infinity when it is empty.
inline double first_entry(double tn, double tf, double t_max) {
  if (tn > tf || tf < 0.0 || tn > t_max) return kInf;
  return std::max(tn, 0.0);
}

// Slab test of a ray against an AABB with precomputed inverse direction
// (inv_d is +-inf for zero components of d). Returns the entry t or infinity.
inline double ray_aabb(const Aabb& b, const Vec3& o, const Vec3& d, const Vec3& inv_d, double t_max,
                       double pad) {
  double tn = 0.0, tf = t_max;
  for (int a = 0; a < 3; ++a) {
    const double lo = b.lo[a] - pad, hi = b.hi[a] + pad;
    if (d[a] == 0.0) {
      if (o[a] < lo || o[a] > hi) return kInf;
      continue;
    }
    double t0 = (lo - o[a]) * inv_d[a], t1 = (hi - o[a]) * inv_d[a];
    if (t0 > t1) std::swap(t0, t1);
    tn = std::max(tn, t0);
    tf = std::min(tf, t1);
  }
  return tn <= tf ? tn : kInf;
}

// Squared distance from p to an AABB (0 inside).
inline double aabb_dist2(const Aabb& b, const Vec3& p) {
  const Vec3 q = (b.lo - p).cwiseMax(p - b.hi).cwiseMax(0.0);
  return q.squaredNorm();
}

// Squared x-y distance from p to an AABB (0 inside its x-y footprint).
inline double aabb_dist2_xy(const Aabb& b, const Vec3& p) {
  const double dx = std::max({b.lo.x() - p.x(), p.x() - b.hi.x(), 0.0});
  const double dy = std::max({b.lo.y() - p.y(), p.y() - b.hi.y(), 0.0});
  return dx * dx + dy * dy;
}

// True when an obstacle at squared AABB distance b2 cannot come strictly
// closer than the signed distance best (the AABB distance is a lower bound
// outside the box; inside it, anything is possible).
inline bool cannot_beat(double b2, double best) {
  if (b2 == 0.0) return false;
  return best < 0.0 || b2 > best * best;
}

// Box ray test in the box frame given cos/sin of its yaw.
double ray_box_cs(const Box& b, double c, double s, const Vec3& o, const Vec3& d, double t_max);
// Signed distance to a box in its frame given cos/sin of its yaw (closest point optional).
double distance_box_cs(const Box& b, double c, double s, const Vec3& p, Vec3* closest);
// Builds the mesh's bounding-volume hierarchy (median split, kLeafSize triangles a leaf).
void build_bvh(TriangleMesh& m);

}  // namespace coadm::geom::internal
