// Static obstacle geometry and the fast analytic queries the simulator uses
// every step: signed distance, contact and ray casting over a uniform 2-D
// grid (x, y) of obstacle bounding boxes. Triangle meshes carry their own
// bounding-volume hierarchy. Bullet (tests/support/bullet_scene.hpp, for tests and benchmarks) mirrors the same
// shapes and is the reference the tests compare these functions against.
//
// Frames and units: world ENU, metres, radians.
#pragma once

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <limits>
#include <span>
#include <string>
#include <vector>

namespace coadm::geom {

using Vec3 = Eigen::Vector3d;

// Axis-aligned bounding box.
struct Aabb {
  Vec3 lo = Vec3::Constant(std::numeric_limits<double>::infinity());
  Vec3 hi = Vec3::Constant(-std::numeric_limits<double>::infinity());
  void extend(const Vec3& p) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  void extend(const Aabb& b) {
    lo = lo.cwiseMin(b.lo);
    hi = hi.cwiseMax(b.hi);
  }
  bool valid() const { return (lo.array() <= hi.array()).all(); }
};

// Vertical cylinder (trees, pillars): axis +z from base.z to base.z + height.
struct Cylinder {
  Vec3 base;      // centre of the bottom disc [m]
  double radius;  // [m]
  double height;  // [m]
};

// Box rotated about the world z axis by yaw (walls, debris).
struct Box {
  Vec3 center;       // [m]
  Vec3 half_extent;  // half sizes along the box's own x, y, z [m]
  double yaw = 0.0;  // rotation about world z [rad]
};

struct Sphere {
  Vec3 center;    // [m]
  double radius;  // [m]
};

// Triangle mesh (terrain, rubble). Triangles index into vertices.
struct TriangleMesh {
  std::vector<Vec3> vertices;                 // [m], world frame
  std::vector<std::array<int, 3>> triangles;  // vertex indices

  // Bounding-volume hierarchy over triangles, built by ObstacleField::build.
  struct Node {
    Aabb box;
    int left = -1, right = -1;  // child nodes, -1 for leaves
    int first = 0, count = 0;   // range into tri_order for leaves
  };
  std::vector<Node> bvh;
  std::vector<int> tri_order;
};

// Reads a Wavefront OBJ file (v and f lines; polygons are fanned into
// triangles; texture/normal indices ignored). Throws UserError naming the
// file and line on malformed input.
TriangleMesh load_obj(const std::string& path);

enum class ShapeKind : uint8_t { kCylinder, kBox, kSphere, kMesh };
const char* to_string(ShapeKind k);

struct Obstacle {
  ShapeKind kind;
  int shape_index;       // index into the field's array for that kind
  double threat_margin;  // safety margin around the geometry [m]
  Aabb bounds;           // of the geometry itself (no margin)
};

// Result of a ray cast; t is infinity and obstacle -1 when nothing is hit.
struct RayHit {
  double t = std::numeric_limits<double>::infinity();
  int obstacle = -1;
  bool hit() const { return obstacle >= 0; }
};

// Nearest obstacle surface to a point.
struct Nearest {
  double distance = std::numeric_limits<double>::infinity();  // signed, < 0 inside [m]
  int obstacle = -1;
  Vec3 closest = Vec3::Zero();  // closest surface point [m]
};

// ---- Analytic primitives (exposed for tests and planners) -----------------
// Ray origin o, unit direction d, t in [0, t_max]; returns the first t of
// entry, or infinity. A ray starting inside a solid returns t = 0.
double ray_cylinder(const Cylinder& c, const Vec3& o, const Vec3& d, double t_max);
double ray_box(const Box& b, const Vec3& o, const Vec3& d, double t_max);
double ray_sphere(const Sphere& s, const Vec3& o, const Vec3& d, double t_max);
double ray_mesh(const TriangleMesh& m, const Vec3& o, const Vec3& d, double t_max);
// Signed distance from p to the surface (negative inside; meshes are treated
// as surfaces: unsigned distance). closest receives the closest surface point.
double distance_cylinder(const Cylinder& c, const Vec3& p, Vec3* closest = nullptr);
double distance_box(const Box& b, const Vec3& p, Vec3* closest = nullptr);
double distance_sphere(const Sphere& s, const Vec3& p, Vec3* closest = nullptr);
double distance_mesh(const TriangleMesh& m, const Vec3& p, Vec3* closest = nullptr);

// The obstacle set of one world, with a uniform x-y grid over bounding boxes.
// Queries are const and thread-safe once build() has been called.
class ObstacleField {
 public:
  int add(const Cylinder& c, double threat_margin = 0.0);
  int add(const Box& b, double threat_margin = 0.0);
  int add(const Sphere& s, double threat_margin = 0.0);
  int add(TriangleMesh m, double threat_margin = 0.0);
  void clear();

  // Builds mesh BVHs and the grid. cell_size [m] trades memory for fewer
  // candidates per query (default suits obstacles of 0.3-5 m).
  void build(double cell_size = 4.0);

  size_t size() const { return obstacles_.size(); }
  bool empty() const { return obstacles_.empty(); }
  const Obstacle& obstacle(int i) const { return obstacles_[static_cast<size_t>(i)]; }
  const std::vector<Cylinder>& cylinders() const { return cylinders_; }
  const std::vector<Box>& boxes() const { return boxes_; }
  const std::vector<Sphere>& spheres() const { return spheres_; }
  const std::vector<TriangleMesh>& meshes() const { return meshes_; }

  // Signed distance from p to obstacle i's surface [m].
  double distance(int i, const Vec3& p, Vec3* closest = nullptr) const;
  // First hit of the ray with obstacle i (infinity if none).
  double raycast(int i, const Vec3& o, const Vec3& d, double t_max) const;

  // Appends to out the ids of obstacles whose bounding box comes within r of
  // p in x-y (each id once; out is cleared first). A superset of the
  // obstacles within r; never misses one.
  void gather(const Vec3& p, double r, std::vector<int>& out) const;

  // Nearest obstacle within max_dist of p (obstacle -1 if none that close).
  Nearest nearest(const Vec3& p, double max_dist) const;
  // Nearest among given candidates (no max distance).
  Nearest nearest(const Vec3& p, std::span<const int> candidates) const;

  // True when a sphere of radius r at p touches any obstacle.
  bool in_contact(const Vec3& p, double r) const;

  // First hit along o + t d (d unit) for t in [0, t_max], over all obstacles.
  RayHit raycast(const Vec3& o, const Vec3& d, double t_max) const;
  // The same over a candidate list (e.g. from gather), for ray fans.
  RayHit raycast(const Vec3& o, const Vec3& d, double t_max, std::span<const int> candidates) const;

 private:
  void cells_overlapping(double x0, double y0, double x1, double y1, int& ix0, int& iy0, int& ix1,
                         int& iy1) const;
  // Calls f(id) once for each obstacle listed in a cell of the x-y range
  // [x0, x1] x [y0, y1] (defined in geometry.cpp; allocation-free).
  template <class F>
  void visit_range(double x0, double y0, double x1, double y1, F&& f) const;
  // Ray test of obstacle i with an AABB early reject; t_max is the current best.
  double raycast_fast(int i, const Vec3& o, const Vec3& d, const Vec3& inv_d, double t_max) const;

  std::vector<Obstacle> obstacles_;
  std::vector<Cylinder> cylinders_;
  std::vector<Box> boxes_;
  std::vector<Sphere> spheres_;
  std::vector<TriangleMesh> meshes_;

  // Grid over the x-y extent of all bounding boxes: CSR lists of ids.
  double cell_ = 4.0;
  double gx0_ = 0.0, gy0_ = 0.0;
  int nx_ = 0, ny_ = 0;
  std::vector<int> cell_start_;  // (nx*ny + 1)
  std::vector<int> cell_ids_;
  std::vector<std::array<int, 4>> obs_cells_;  // per obstacle: ix0, iy0, ix1, iy1
  std::vector<std::array<double, 2>> box_cs_;  // per box: cos(yaw), sin(yaw)
  bool built_ = false;
};

}  // namespace coadm::geom
