// Triangle meshes: their BVH, ray and distance queries, and OBJ loading.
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

namespace internal {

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

}  // namespace internal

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

}  // namespace coadm::geom
