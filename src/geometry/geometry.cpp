// Analytic shape queries, OBJ loading, mesh BVHs and the obstacle grid.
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

namespace coadm::geom {

namespace {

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

bool finite(const Vec3& v) {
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

// Möller–Trumbore ray/triangle test; returns t in [0, t_max] or infinity.
inline double ray_triangle(const Vec3& a, const Vec3& b, const Vec3& c, const Vec3& o,
                           const Vec3& d, double t_max) {
  const Vec3 e1 = b - a, e2 = c - a;
  const Vec3 pv = d.cross(e2);
  const double det = e1.dot(pv);
  // Parallel (or degenerate) triangle: no single hit point.
  if (det * det <= 1e-24 * e1.squaredNorm() * e2.squaredNorm() || det == 0.0) return kInf;
  const double inv = 1.0 / det;
  const Vec3 tv = o - a;
  const double u = tv.dot(pv) * inv;
  if (u < -kBaryEps || u > 1.0 + kBaryEps) return kInf;
  const Vec3 qv = tv.cross(e1);
  const double v = d.dot(qv) * inv;
  if (v < -kBaryEps || u + v > 1.0 + kBaryEps) return kInf;
  const double t = e2.dot(qv) * inv;
  if (t < 0.0 || t > t_max) return kInf;
  return t;
}

// Closest point on segment [a, b] to p.
inline Vec3 closest_on_segment(const Vec3& p, const Vec3& a, const Vec3& b) {
  const Vec3 ab = b - a;
  const double l2 = ab.squaredNorm();
  if (l2 <= 0.0) return a;
  const double t = std::clamp((p - a).dot(ab) / l2, 0.0, 1.0);
  return a + t * ab;
}

// Closest point on triangle abc to p (Ericson, Real-Time Collision Detection 5.1.5).
Vec3 closest_on_triangle(const Vec3& p, const Vec3& a, const Vec3& b, const Vec3& c) {
  const Vec3 ab = b - a, ac = c - a, ap = p - a;
  const double d1 = ab.dot(ap), d2 = ac.dot(ap);
  if (d1 <= 0.0 && d2 <= 0.0) return a;
  const Vec3 bp = p - b;
  const double d3 = ab.dot(bp), d4 = ac.dot(bp);
  if (d3 >= 0.0 && d4 <= d3) return b;
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0) return a + (d1 / (d1 - d3)) * ab;
  const Vec3 cp = p - c;
  const double d5 = ab.dot(cp), d6 = ac.dot(cp);
  if (d6 >= 0.0 && d5 <= d6) return c;
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0) return a + (d2 / (d2 - d6)) * ac;
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0) {
    return b + ((d4 - d3) / ((d4 - d3) + (d5 - d6))) * (c - b);
  }
  const double denom = va + vb + vc;
  if (!(denom > 0.0)) {
    // Degenerate (zero-area) triangle: nearest of its three edges.
    Vec3 best = closest_on_segment(p, a, b);
    for (const Vec3& q : {closest_on_segment(p, b, c), closest_on_segment(p, c, a)}) {
      if ((q - p).squaredNorm() < (best - p).squaredNorm()) best = q;
    }
    return best;
  }
  const double v = vb / denom, w = vc / denom;
  return a + v * ab + w * ac;
}

// Bounds of one triangle.
inline Aabb triangle_box(const TriangleMesh& m, int tri) {
  Aabb b;
  for (int k : m.triangles[static_cast<size_t>(tri)]) b.extend(m.vertices[static_cast<size_t>(k)]);
  return b;
}

inline const Vec3& vert(const TriangleMesh& m, int tri, int k) {
  return m
      .vertices[static_cast<size_t>(m.triangles[static_cast<size_t>(tri)][static_cast<size_t>(k)])];
}

// Recursive median-split BVH build over tri_order[first, first + count).
int build_node(TriangleMesh& m, const std::vector<Vec3>& centroid, int first, int count) {
  const int id = static_cast<int>(m.bvh.size());
  m.bvh.emplace_back();
  Aabb box, cbox;
  for (int i = first; i < first + count; ++i) {
    const int t = m.tri_order[static_cast<size_t>(i)];
    box.extend(triangle_box(m, t));
    cbox.extend(centroid[static_cast<size_t>(t)]);
  }
  m.bvh[static_cast<size_t>(id)].box = box;
  if (count <= kLeafSize) {
    m.bvh[static_cast<size_t>(id)].first = first;
    m.bvh[static_cast<size_t>(id)].count = count;
    return id;
  }
  // Median split along the longest axis of the centroid bounds.
  int axis;
  (cbox.hi - cbox.lo).maxCoeff(&axis);
  const int half = count / 2;
  auto begin = m.tri_order.begin() + first;
  std::nth_element(begin, begin + half, begin + count, [&](int a, int b) {
    return centroid[static_cast<size_t>(a)][axis] < centroid[static_cast<size_t>(b)][axis];
  });
  const int left = build_node(m, centroid, first, half);
  const int right = build_node(m, centroid, first + half, count - half);
  m.bvh[static_cast<size_t>(id)].left = left;
  m.bvh[static_cast<size_t>(id)].right = right;
  return id;
}

void build_bvh(TriangleMesh& m) {
  m.bvh.clear();
  m.tri_order.resize(m.triangles.size());
  std::vector<Vec3> centroid(m.triangles.size());
  for (size_t t = 0; t < m.triangles.size(); ++t) {
    m.tri_order[t] = static_cast<int>(t);
    const int ti = static_cast<int>(t);
    centroid[t] = (vert(m, ti, 0) + vert(m, ti, 1) + vert(m, ti, 2)) / 3.0;
  }
  if (m.triangles.empty()) return;
  m.bvh.reserve(2 * m.triangles.size() / kLeafSize + 2);
  build_node(m, centroid, 0, static_cast<int>(m.triangles.size()));
}

// True when an obstacle at squared AABB distance b2 cannot come strictly
// closer than the signed distance best (the AABB distance is a lower bound
// outside the box; inside it, anything is possible).
inline bool cannot_beat(double b2, double best) {
  if (b2 == 0.0) return false;
  return best < 0.0 || b2 > best * best;
}

// Validation of user-supplied shapes.
void check_margin(double margin) {
  if (!(std::isfinite(margin) && margin >= 0.0)) {
    throw UserError("obstacle threat_margin must be finite and >= 0, got " +
                    std::to_string(margin));
  }
}

// Parses an integer token prefix (before any '/') of an OBJ face vertex.
bool parse_face_index(std::string_view tok, long& out) {
  const size_t slash = tok.find('/');
  const std::string_view num = tok.substr(0, slash);
  if (num.empty()) return false;
  const char* b = num.data();
  const char* e = num.data() + num.size();
  if (*b == '+') ++b;
  const auto [ptr, ec] = std::from_chars(b, e, out);
  return ec == std::errc() && ptr == e;
}

bool parse_double(std::string_view tok, double& out) {
  const char* b = tok.data();
  const char* e = tok.data() + tok.size();
  if (b != e && *b == '+') ++b;
  const auto [ptr, ec] = std::from_chars(b, e, out);
  return ec == std::errc() && ptr == e && std::isfinite(out);
}

// Splits s at blanks into at most max tokens; returns the count (more than
// max tokens are counted but not stored).
template <size_t N>
size_t split(std::string_view s, std::array<std::string_view, N>& tok,
             std::vector<std::string_view>& extra) {
  size_t n = 0;
  extra.clear();
  size_t i = 0;
  while (i < s.size()) {
    while (i < s.size() && (s[i] == ' ' || s[i] == '\t' || s[i] == '\r')) ++i;
    if (i >= s.size()) break;
    size_t j = i;
    while (j < s.size() && s[j] != ' ' && s[j] != '\t' && s[j] != '\r') ++j;
    if (n < N) {
      tok[n] = s.substr(i, j - i);
    } else {
      extra.push_back(s.substr(i, j - i));
    }
    ++n;
    i = j;
  }
  return n;
}

}  // namespace

// ---- Analytic primitives ---------------------------------------------------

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

double ray_mesh(const TriangleMesh& m, const Vec3& o, const Vec3& d, double t_max) {
  double best = kInf;
  double limit = t_max;
  if (m.bvh.empty()) {
    // No BVH (mesh not built into a field): test every triangle.
    for (size_t t = 0; t < m.triangles.size(); ++t) {
      const int ti = static_cast<int>(t);
      const double th = ray_triangle(vert(m, ti, 0), vert(m, ti, 1), vert(m, ti, 2), o, d, limit);
      if (th < best) best = limit = th;
    }
    return best;
  }
  const Vec3 inv_d = d.cwiseInverse();
  int stack[kStackSize];
  int top = 0;
  stack[top++] = 0;
  while (top > 0) {
    const TriangleMesh::Node& n = m.bvh[static_cast<size_t>(stack[--top])];
    if (ray_aabb(n.box, o, d, inv_d, limit, kAabbPad) == kInf) continue;
    if (n.left < 0) {
      for (int i = n.first; i < n.first + n.count; ++i) {
        const int ti = m.tri_order[static_cast<size_t>(i)];
        const double th = ray_triangle(vert(m, ti, 0), vert(m, ti, 1), vert(m, ti, 2), o, d, limit);
        if (th < best) best = limit = th;
      }
      continue;
    }
    // Push the farther child first so the nearer one is visited first.
    const double tl =
        ray_aabb(m.bvh[static_cast<size_t>(n.left)].box, o, d, inv_d, limit, kAabbPad);
    const double tr =
        ray_aabb(m.bvh[static_cast<size_t>(n.right)].box, o, d, inv_d, limit, kAabbPad);
    const bool left_first = tl <= tr;
    const int near_c = left_first ? n.left : n.right, far_c = left_first ? n.right : n.left;
    const double t_near = left_first ? tl : tr, t_far = left_first ? tr : tl;
    COADM_CHECK(top + 2 <= kStackSize, "mesh BVH deeper than the traversal stack");
    if (t_far != kInf) stack[top++] = far_c;
    if (t_near != kInf) stack[top++] = near_c;
  }
  return best;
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

double distance_mesh(const TriangleMesh& m, const Vec3& p, Vec3* closest) {
  double best2 = kInf;
  Vec3 best_pt = Vec3::Zero();
  auto test_tri = [&](int ti) {
    const Vec3 q = closest_on_triangle(p, vert(m, ti, 0), vert(m, ti, 1), vert(m, ti, 2));
    const double d2 = (q - p).squaredNorm();
    if (d2 < best2) {
      best2 = d2;
      best_pt = q;
    }
  };
  if (m.bvh.empty()) {
    for (size_t t = 0; t < m.triangles.size(); ++t) test_tri(static_cast<int>(t));
  } else {
    int stack[kStackSize];
    int top = 0;
    stack[top++] = 0;
    while (top > 0) {
      const TriangleMesh::Node& n = m.bvh[static_cast<size_t>(stack[--top])];
      if (aabb_dist2(n.box, p) >= best2) continue;
      if (n.left < 0) {
        for (int i = n.first; i < n.first + n.count; ++i)
          test_tri(m.tri_order[static_cast<size_t>(i)]);
        continue;
      }
      // Visit the nearer child first.
      const double dl = aabb_dist2(m.bvh[static_cast<size_t>(n.left)].box, p);
      const double dr = aabb_dist2(m.bvh[static_cast<size_t>(n.right)].box, p);
      COADM_CHECK(top + 2 <= kStackSize, "mesh BVH deeper than the traversal stack");
      if (dl <= dr) {
        stack[top++] = n.right;
        stack[top++] = n.left;
      } else {
        stack[top++] = n.left;
        stack[top++] = n.right;
      }
    }
  }
  if (closest) *closest = best_pt;
  return std::sqrt(best2);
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

// ---- OBJ loading -------------------------------------------------------------

TriangleMesh load_obj(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw UserError("cannot open OBJ file '" + path + "'");
  TriangleMesh m;
  std::string line;
  std::array<std::string_view, 8> tok;
  std::vector<std::string_view> extra;
  std::vector<int> face;
  int line_no = 0;
  auto fail = [&](const std::string& why) {
    throw UserError(path + ":" + std::to_string(line_no) + ": " + why);
  };
  while (std::getline(in, line)) {
    ++line_no;
    std::string_view s(line);
    if (const size_t hash = s.find('#'); hash != std::string_view::npos) s = s.substr(0, hash);
    const size_t n = split(s, tok, extra);
    if (n == 0) continue;
    auto token = [&](size_t i) { return i < tok.size() ? tok[i] : extra[i - tok.size()]; };
    if (tok[0] == "v") {
      // v x y z [w]
      // (optionally w, or r g b vertex colours, which are checked and ignored)
      if (n < 4 || n > 7) fail("vertex needs 3 coordinates, got '" + line + "'");
      double v[7];
      for (size_t a = 1; a < n; ++a) {
        if (!parse_double(token(a), v[a - 1])) {
          fail("bad vertex coordinate '" + std::string(token(a)) + "'");
        }
      }
      m.vertices.emplace_back(v[0], v[1], v[2]);
    } else if (tok[0] == "f") {
      // f i[/t[/n]] ... with 1-based or negative (relative) indices; fanned.
      if (n < 4) fail("face needs at least 3 vertices, got '" + line + "'");
      face.clear();
      const long nv = static_cast<long>(m.vertices.size());
      for (size_t i = 1; i < n; ++i) {
        long idx;
        const std::string_view t = token(i);
        if (!parse_face_index(t, idx) || idx == 0) fail("bad face index '" + std::string(t) + "'");
        const long zero_based = idx > 0 ? idx - 1 : nv + idx;
        if (zero_based < 0 || zero_based >= nv) {
          fail("face index " + std::to_string(idx) + " out of range (" + std::to_string(nv) +
               " vertices so far)");
        }
        face.push_back(static_cast<int>(zero_based));
      }
      for (size_t i = 1; i + 1 < face.size(); ++i)
        m.triangles.push_back({face[0], face[i], face[i + 1]});
    }
    // Other records (vn, vt, o, g, s, usemtl, mtllib, l, ...) are ignored.
  }
  if (in.bad()) throw UserError("error reading OBJ file '" + path + "'");
  if (m.triangles.empty()) throw UserError(path + ": OBJ file has no faces");
  return m;
}

// ---- ObstacleField -------------------------------------------------------------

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
