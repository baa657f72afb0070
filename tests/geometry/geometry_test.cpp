// Analytic shape queries against hand-computed values, OBJ loading, and the
// ObstacleField grid queries against brute force over random scenes.
#include "geometry/geometry.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <string>
#include <vector>

#include "core/error.hpp"
#include "core/rng.hpp"

namespace coadm::geom {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kTol = 1e-12;

Vec3 unit(double x, double y, double z) {
  return Vec3(x, y, z).normalized();
}

void expect_vec_near(const Vec3& a, const Vec3& b, double tol = kTol) {
  EXPECT_NEAR(a.x(), b.x(), tol);
  EXPECT_NEAR(a.y(), b.y(), tol);
  EXPECT_NEAR(a.z(), b.z(), tol);
}

// ---- Cylinder -----------------------------------------------------------------

TEST(Cylinder, RayHitsSideFromOutside) {
  const Cylinder c{Vec3(0, 0, 0), 1.0, 2.0};
  EXPECT_NEAR(ray_cylinder(c, Vec3(-5, 0, 1), Vec3(1, 0, 0), 100.0), 4.0, kTol);
  // Offset base.
  const Cylinder c2{Vec3(10, -3, 2), 0.5, 4.0};
  EXPECT_NEAR(ray_cylinder(c2, Vec3(10, 5, 3), Vec3(0, -1, 0), 100.0), 7.5, kTol);
}

TEST(Cylinder, RayMisses) {
  const Cylinder c{Vec3(0, 0, 0), 1.0, 2.0};
  EXPECT_EQ(ray_cylinder(c, Vec3(-5, 2, 1), Vec3(1, 0, 0), 100.0), kInf);   // beside
  EXPECT_EQ(ray_cylinder(c, Vec3(-5, 0, 3), Vec3(1, 0, 0), 100.0), kInf);   // above
  EXPECT_EQ(ray_cylinder(c, Vec3(-5, 0, -1), Vec3(1, 0, 0), 100.0), kInf);  // below
  EXPECT_EQ(ray_cylinder(c, Vec3(-5, 0, 1), Vec3(-1, 0, 0), 100.0), kInf);  // away
  EXPECT_EQ(ray_cylinder(c, Vec3(-5, 0, 1), Vec3(1, 0, 0), 3.999), kInf);   // too short
  EXPECT_NEAR(ray_cylinder(c, Vec3(-5, 0, 1), Vec3(1, 0, 0), 4.0), 4.0, kTol);
}

TEST(Cylinder, RayStartingInsideReturnsZero) {
  const Cylinder c{Vec3(0, 0, 0), 1.0, 2.0};
  EXPECT_EQ(ray_cylinder(c, Vec3(0.2, 0.3, 1.0), Vec3(1, 0, 0), 10.0), 0.0);
  EXPECT_EQ(ray_cylinder(c, Vec3(0.2, 0.3, 1.0), Vec3(0, 0, 1), 10.0), 0.0);
}

TEST(Cylinder, RayHitsCaps) {
  const Cylinder c{Vec3(0, 0, 0), 1.0, 2.0};
  EXPECT_NEAR(ray_cylinder(c, Vec3(0.5, 0, 5), Vec3(0, 0, -1), 10.0), 3.0, kTol);  // top
  EXPECT_NEAR(ray_cylinder(c, Vec3(0, 0.5, -1), Vec3(0, 0, 1), 10.0), 1.0, kTol);  // bottom
  // Oblique ray that enters through the top disc at x = 0.
  EXPECT_NEAR(ray_cylinder(c, Vec3(-2, 0, 4), unit(1, 0, -1), 10.0), 2.0 * std::sqrt(2.0), kTol);
  // Vertical ray just outside the rim misses.
  EXPECT_EQ(ray_cylinder(c, Vec3(1.0001, 0, 5), Vec3(0, 0, -1), 10.0), kInf);
}

TEST(Cylinder, RayGrazesSide) {
  const Cylinder c{Vec3(0, 0, 0), 1.0, 2.0};
  EXPECT_NEAR(ray_cylinder(c, Vec3(-5, 1, 1), Vec3(1, 0, 0), 10.0), 5.0, 1e-9);  // tangent
  EXPECT_EQ(ray_cylinder(c, Vec3(-5, 1 + 1e-9, 1), Vec3(1, 0, 0), 10.0), kInf);
}

TEST(Cylinder, SignedDistance) {
  const Cylinder c{Vec3(0, 0, 0), 1.0, 2.0};
  Vec3 q;
  EXPECT_NEAR(distance_cylinder(c, Vec3(3, 0, 1), &q), 2.0, kTol);
  expect_vec_near(q, Vec3(1, 0, 1));
  EXPECT_NEAR(distance_cylinder(c, Vec3(0, 0, 5), &q), 3.0, kTol);
  expect_vec_near(q, Vec3(0, 0, 2));
  EXPECT_NEAR(distance_cylinder(c, Vec3(2, 0, 3), &q), std::sqrt(2.0), kTol);  // rim
  expect_vec_near(q, Vec3(1, 0, 2));
  EXPECT_NEAR(distance_cylinder(c, Vec3(0, 0.5, 1), &q), -0.5, kTol);  // inside, side nearer
  expect_vec_near(q, Vec3(0, 1, 1));
  EXPECT_NEAR(distance_cylinder(c, Vec3(0.1, 0, 1.9), &q), -0.1, kTol);  // inside, top nearer
  expect_vec_near(q, Vec3(0.1, 0, 2));
  EXPECT_NEAR(distance_cylinder(c, Vec3(0.1, 0, 0.05), &q), -0.05, kTol);  // bottom nearer
  expect_vec_near(q, Vec3(0.1, 0, 0));
  const Cylinder c2{Vec3(10, -3, 2), 0.5, 4.0};
  EXPECT_NEAR(distance_cylinder(c2, Vec3(10, -6, 4)), 2.5, kTol);
}

// ---- Box ----------------------------------------------------------------------

TEST(Box, RayAxisAlignedAndRotated) {
  const Box b{Vec3(0, 0, 0), Vec3(2, 1, 0.5), 0.0};
  EXPECT_NEAR(ray_box(b, Vec3(-5, 0, 0), Vec3(1, 0, 0), 10.0), 3.0, kTol);
  EXPECT_EQ(ray_box(b, Vec3(-5, 1.5, 0), Vec3(1, 0, 0), 10.0), kInf);
  EXPECT_NEAR(ray_box(b, Vec3(0, 0, 3), Vec3(0, 0, -1), 10.0), 2.5, kTol);
  // Quarter turn: the long side now lies along world y.
  const Box r{Vec3(0, 0, 0), Vec3(2, 1, 0.5), std::numbers::pi / 2};
  EXPECT_NEAR(ray_box(r, Vec3(-5, 0, 0), Vec3(1, 0, 0), 10.0), 4.0, kTol);
  EXPECT_NEAR(ray_box(r, Vec3(-5, 1.5, 0), Vec3(1, 0, 0), 10.0), 4.0, kTol);
  // 45 degrees: a unit-half cube shows its corner at x = -sqrt(2).
  const Box d{Vec3(0, 0, 0), Vec3(1, 1, 0.5), std::numbers::pi / 4};
  EXPECT_NEAR(ray_box(d, Vec3(-5, 0, 0), Vec3(1, 0, 0), 10.0), 5.0 - std::sqrt(2.0), kTol);
  EXPECT_EQ(ray_box(d, Vec3(-5, 1.42, 0), Vec3(1, 0, 0), 10.0), kInf);
  // At y = 1.4 the diamond |x| + |y| <= sqrt(2) starts at x = -(sqrt(2) - 1.4).
  EXPECT_NEAR(ray_box(d, Vec3(-5, 1.40, 0), Vec3(1, 0, 0), 10.0), 5.0 - (std::sqrt(2.0) - 1.4),
              1e-9);
}

TEST(Box, RayInsideTooShortAndAway) {
  const Box b{Vec3(1, 2, 3), Vec3(2, 1, 0.5), 0.3};
  EXPECT_EQ(ray_box(b, Vec3(1.2, 2.1, 3.0), unit(1, 1, 0), 10.0), 0.0);
  const Box a{Vec3(0, 0, 0), Vec3(2, 1, 0.5), 0.0};
  EXPECT_EQ(ray_box(a, Vec3(-5, 0, 0), Vec3(1, 0, 0), 2.9), kInf);
  EXPECT_EQ(ray_box(a, Vec3(-5, 0, 0), Vec3(-1, 0, 0), 10.0), kInf);
  // Grazing the top face plane exactly counts as a hit at the edge.
  EXPECT_NEAR(ray_box(a, Vec3(-5, 0, 0.5), Vec3(1, 0, 0), 10.0), 3.0, kTol);
  EXPECT_EQ(ray_box(a, Vec3(-5, 0, 0.5 + 1e-9), Vec3(1, 0, 0), 10.0), kInf);
}

TEST(Box, SignedDistance) {
  const Box b{Vec3(0, 0, 0), Vec3(2, 1, 0.5), 0.0};
  Vec3 q;
  EXPECT_NEAR(distance_box(b, Vec3(4, 0, 0), &q), 2.0, kTol);
  expect_vec_near(q, Vec3(2, 0, 0));
  EXPECT_NEAR(distance_box(b, Vec3(3, 2, 0), &q), std::sqrt(2.0), kTol);  // edge region
  expect_vec_near(q, Vec3(2, 1, 0));
  EXPECT_NEAR(distance_box(b, Vec3(1.5, 0, 0.2), &q), -0.3, kTol);  // inside: top face nearer
  expect_vec_near(q, Vec3(1.5, 0, 0.5));
  EXPECT_NEAR(distance_box(b, Vec3(1.9, 0, 0), &q), -0.1, kTol);  // inside: +x face nearer
  expect_vec_near(q, Vec3(2, 0, 0));
  const Box r{Vec3(1, 1, 0), Vec3(2, 1, 0.5), std::numbers::pi / 2};
  EXPECT_NEAR(distance_box(r, Vec3(1, 5, 0), &q), 2.0, kTol);
  expect_vec_near(q, Vec3(1, 3, 0));
  EXPECT_NEAR(distance_box(r, Vec3(3, 1, 0), &q), 1.0, kTol);
  expect_vec_near(q, Vec3(2, 1, 0));
}

// ---- Sphere -------------------------------------------------------------------

TEST(Sphere, RayAndDistance) {
  const Sphere s{Vec3(1, 2, 3), 2.0};
  EXPECT_NEAR(ray_sphere(s, Vec3(1, 2, -5), Vec3(0, 0, 1), 10.0), 6.0, kTol);
  EXPECT_EQ(ray_sphere(s, Vec3(1, 2, -5), Vec3(0, 0, 1), 5.9), kInf);
  EXPECT_EQ(ray_sphere(s, Vec3(1, 2, 10), Vec3(0, 0, 1), 100.0), kInf);         // behind
  EXPECT_EQ(ray_sphere(s, Vec3(1, 4.1, -5), Vec3(0, 0, 1), 100.0), kInf);       // beside
  EXPECT_EQ(ray_sphere(s, Vec3(1.5, 2, 3), Vec3(0, 0, 1), 100.0), 0.0);         // inside
  EXPECT_NEAR(ray_sphere(s, Vec3(1, 4, -5), Vec3(0, 0, 1), 100.0), 8.0, 1e-6);  // tangent
  Vec3 q;
  EXPECT_NEAR(distance_sphere(s, Vec3(1, 2, 8), &q), 3.0, kTol);
  expect_vec_near(q, Vec3(1, 2, 5));
  EXPECT_NEAR(distance_sphere(s, Vec3(1.5, 2, 3), &q), -1.5, kTol);
  expect_vec_near(q, Vec3(3, 2, 3));
}

// ---- Mesh ---------------------------------------------------------------------

TriangleMesh unit_square() {
  TriangleMesh m;
  m.vertices = {Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(1, 1, 0), Vec3(0, 1, 0)};
  m.triangles = {{0, 1, 2}, {0, 2, 3}};
  return m;
}

TEST(Mesh, RayOnTwoTriangleSquare) {
  const TriangleMesh m = unit_square();
  EXPECT_NEAR(ray_mesh(m, Vec3(0.3, 0.6, 2), Vec3(0, 0, -1), 10.0), 2.0, kTol);
  EXPECT_NEAR(ray_mesh(m, Vec3(0.7, 0.2, 2), Vec3(0, 0, -1), 10.0), 2.0, kTol);
  EXPECT_NEAR(ray_mesh(m, Vec3(0.3, 0.6, -1), Vec3(0, 0, 1), 10.0), 1.0, kTol);  // from below
  EXPECT_NEAR(ray_mesh(m, Vec3(0.5, 0.5, 1), Vec3(0, 0, -1), 10.0), 1.0, kTol);  // diagonal
  EXPECT_NEAR(ray_mesh(m, Vec3(-1, 0.5, 1), unit(1, 0, -1), 10.0), std::sqrt(2.0), kTol);
  EXPECT_EQ(ray_mesh(m, Vec3(1.5, 0.5, 1), Vec3(0, 0, -1), 10.0), kInf);
  EXPECT_EQ(ray_mesh(m, Vec3(0.5, 0.5, 1), Vec3(0, 0, -1), 0.9), kInf);
  EXPECT_EQ(ray_mesh(m, Vec3(-1, 0.5, 0), Vec3(1, 0, 0), 10.0), kInf);  // in-plane
}

TEST(Mesh, DistanceOnTwoTriangleSquare) {
  const TriangleMesh m = unit_square();
  Vec3 q;
  EXPECT_NEAR(distance_mesh(m, Vec3(0.5, 0.25, 3), &q), 3.0, kTol);
  expect_vec_near(q, Vec3(0.5, 0.25, 0));
  EXPECT_NEAR(distance_mesh(m, Vec3(0.25, 0.5, -2), &q), 2.0, kTol);  // unsigned below
  expect_vec_near(q, Vec3(0.25, 0.5, 0));
  EXPECT_NEAR(distance_mesh(m, Vec3(2, 0.5, 0), &q), 1.0, kTol);
  expect_vec_near(q, Vec3(1, 0.5, 0));
  EXPECT_NEAR(distance_mesh(m, Vec3(2, 2, 1), &q), std::sqrt(3.0), kTol);
  expect_vec_near(q, Vec3(1, 1, 0));
}

// Bumpy heightfield patch of (n-1)^2 * 2 triangles over [x0, x0 + n - 1]^2.
TriangleMesh heightfield(Rng& rng, int n, double x0, double y0, double z0, double bump) {
  TriangleMesh m;
  for (int j = 0; j < n; ++j) {
    for (int i = 0; i < n; ++i) m.vertices.emplace_back(x0 + i, y0 + j, z0 + rng.uniform(0, bump));
  }
  for (int j = 0; j + 1 < n; ++j) {
    for (int i = 0; i + 1 < n; ++i) {
      const int a = j * n + i, b = a + 1, c = a + n + 1, d = a + n;
      m.triangles.push_back({a, b, c});
      m.triangles.push_back({a, c, d});
    }
  }
  return m;
}

Vec3 random_unit(Rng& rng) {
  Vec3 v(rng.normal(), rng.normal(), rng.normal());
  return v.normalized();
}

TEST(Mesh, BvhMatchesBruteForce) {
  Rng rng(7);
  const TriangleMesh raw = heightfield(rng, 21, -10, -10, 0.0, 2.0);  // 800 triangles
  ObstacleField f;
  f.add(raw);
  f.build();
  const TriangleMesh& m = f.meshes()[0];
  // Structure: every triangle in exactly one leaf, leaves of <= 4 triangles.
  ASSERT_FALSE(m.bvh.empty());
  std::vector<int> seen(raw.triangles.size(), 0);
  for (const auto& n : m.bvh) {
    if (n.left >= 0) continue;
    EXPECT_LE(n.count, 4);
    for (int i = n.first; i < n.first + n.count; ++i)
      ++seen[static_cast<size_t>(m.tri_order[static_cast<size_t>(i)])];
  }
  EXPECT_TRUE(std::all_of(seen.begin(), seen.end(), [](int c) { return c == 1; }));
  int hits = 0;
  for (int k = 0; k < 2000; ++k) {
    const Vec3 o(rng.uniform(-12, 12), rng.uniform(-12, 12), rng.uniform(-3, 5));
    const Vec3 d = random_unit(rng);
    const double t_bvh = ray_mesh(m, o, d, 30.0), t_raw = ray_mesh(raw, o, d, 30.0);
    EXPECT_EQ(t_bvh == kInf, t_raw == kInf);
    if (t_raw != kInf) {
      ++hits;
      EXPECT_NEAR(t_bvh, t_raw, 1e-12);
    }
    Vec3 qb, qr;
    EXPECT_NEAR(distance_mesh(m, o, &qb), distance_mesh(raw, o, &qr), 1e-12);
  }
  EXPECT_GT(hits, 200);
}

// ---- OBJ ----------------------------------------------------------------------

std::filesystem::path temp_dir() {
  const auto dir =
      std::filesystem::temp_directory_path() /
      ("coadm_geometry_test_" + std::to_string(::testing::UnitTest::GetInstance()->random_seed()) +
       "_" + ::testing::UnitTest::GetInstance()->current_test_info()->name());
  std::filesystem::create_directories(dir);
  return dir;
}

std::string write_file(const std::filesystem::path& p, const std::string& text) {
  std::ofstream(p) << text;
  return p.string();
}

TEST(Obj, LoadsFansAndRelativeIndices) {
  const auto dir = temp_dir();
  const std::string path = write_file(dir / "quad.obj",
                                      "# a quad and a triangle\n"
                                      "o thing\n"
                                      "v 0 0 0\n"
                                      "v 1 0 0\n"
                                      "v 1 1 0\n"
                                      "v 0 1 0   # trailing comment\n"
                                      "vn 0 0 1\n"
                                      "vt 0 0\n"
                                      "f 1/1/1 2/1/1 3/1/1 4/1/1\n"
                                      "v 0 0 1.5\n"
                                      "f -1 1//1 -4\n");
  const TriangleMesh m = load_obj(path);
  ASSERT_EQ(m.vertices.size(), 5u);
  EXPECT_NEAR(m.vertices[4].z(), 1.5, 0.0);
  ASSERT_EQ(m.triangles.size(), 3u);
  EXPECT_EQ(m.triangles[0], (std::array<int, 3>{0, 1, 2}));
  EXPECT_EQ(m.triangles[1], (std::array<int, 3>{0, 2, 3}));
  EXPECT_EQ(m.triangles[2], (std::array<int, 3>{4, 0, 1}));
  // The loaded quad works as a mesh.
  EXPECT_NEAR(ray_mesh(m, Vec3(0.5, 0.5, 1), Vec3(0, 0, -1), 10.0), 1.0, kTol);
  std::filesystem::remove_all(dir);
}

std::string load_error(const std::string& path) {
  try {
    load_obj(path);
  } catch (const UserError& e) {
    return e.what();
  }
  return "";
}

TEST(Obj, LongPolygonIsFanned) {
  const auto dir = temp_dir();
  std::string text, face = "f";
  for (int i = 0; i < 10; ++i) {
    const double a = 2.0 * std::numbers::pi * i / 10;
    text += "v " + std::to_string(std::cos(a)) + " " + std::to_string(std::sin(a)) + " 0\n";
    face += " " + std::to_string(i + 1);
  }
  const TriangleMesh m = load_obj(write_file(dir / "decagon.obj", text + face + "\n"));
  ASSERT_EQ(m.triangles.size(), 8u);
  for (size_t i = 0; i < m.triangles.size(); ++i) {
    const int k = static_cast<int>(i);
    EXPECT_EQ(m.triangles[i], (std::array<int, 3>{0, k + 1, k + 2}));
  }
  std::filesystem::remove_all(dir);
}

TEST(Obj, ErrorsNameFileAndLine) {
  const auto dir = temp_dir();
  const std::string range = write_file(dir / "range.obj", "v 0 0 0\nv 1 0 0\n\nv 1 1 0\nf 1 2 9\n");
  EXPECT_NE(load_error(range).find(range + ":5:"), std::string::npos) << load_error(range);
  const std::string rel = write_file(dir / "rel.obj", "v 0 0 0\nf -1 -2 -3\n");
  EXPECT_NE(load_error(rel).find(rel + ":2:"), std::string::npos) << load_error(rel);
  const std::string vert = write_file(dir / "vert.obj", "v 0 0 0\nv 1 x 0\n");
  EXPECT_NE(load_error(vert).find(vert + ":2:"), std::string::npos) << load_error(vert);
  const std::string shortv = write_file(dir / "short.obj", "v 0 0\n");
  EXPECT_NE(load_error(shortv).find(shortv + ":1:"), std::string::npos) << load_error(shortv);
  const std::string zero = write_file(dir / "zero.obj", "v 0 0 0\nv 1 0 0\nv 1 1 0\nf 0 1 2\n");
  EXPECT_NE(load_error(zero).find(zero + ":4:"), std::string::npos) << load_error(zero);
  const std::string two = write_file(dir / "two.obj", "v 0 0 0\nv 1 0 0\n# x\nf 1 2\n");
  EXPECT_NE(load_error(two).find(two + ":4:"), std::string::npos) << load_error(two);
  const std::string missing = (dir / "missing.obj").string();
  EXPECT_NE(load_error(missing).find(missing), std::string::npos);
  std::filesystem::remove_all(dir);
}

// ---- ObstacleField ------------------------------------------------------------

// Random scene of mixed shapes over [0, 60] x [0, 40] with one mesh patch.
ObstacleField random_field(uint64_t seed, double cell) {
  Rng rng(seed);
  ObstacleField f;
  for (int i = 0; i < 40; ++i) {
    f.add(Cylinder{Vec3(rng.uniform(0, 60), rng.uniform(0, 40), rng.uniform(-1, 1)),
                   rng.uniform(0.2, 2.0), rng.uniform(1, 10)});
  }
  for (int i = 0; i < 25; ++i) {
    f.add(Box{Vec3(rng.uniform(0, 60), rng.uniform(0, 40), rng.uniform(0, 4)),
              Vec3(rng.uniform(0.2, 5), rng.uniform(0.2, 3), rng.uniform(0.2, 2)),
              rng.uniform(-3.2, 3.2)});
  }
  for (int i = 0; i < 25; ++i) {
    f.add(Sphere{Vec3(rng.uniform(0, 60), rng.uniform(0, 40), rng.uniform(0, 6)),
                 rng.uniform(0.2, 3)});
  }
  f.add(heightfield(rng, 6, rng.uniform(0, 50), rng.uniform(0, 30), rng.uniform(-0.5, 0.5), 1.5));
  f.build(cell);
  return f;
}

// Query point, sometimes well outside the grid extent.
Vec3 random_point(Rng& rng) {
  return Vec3(rng.uniform(-20, 80), rng.uniform(-20, 60), rng.uniform(-3, 12));
}

class FieldTest : public ::testing::TestWithParam<double> {};

TEST_P(FieldTest, GatherIsExactBoundingBoxSetAndSuperset) {
  const ObstacleField f = random_field(11, GetParam());
  Rng rng(12);
  std::vector<int> out;
  size_t total = 0;
  for (int k = 0; k < 2000; ++k) {
    const Vec3 p = random_point(rng);
    const double r = rng.uniform(0, 12);
    f.gather(p, r, out);
    std::vector<int> sorted = out;
    std::sort(sorted.begin(), sorted.end());
    EXPECT_TRUE(std::adjacent_find(sorted.begin(), sorted.end()) == sorted.end()) << "duplicate id";
    total += out.size();
    for (int i = 0; i < static_cast<int>(f.size()); ++i) {
      const Aabb& b = f.obstacle(i).bounds;
      const double dx = std::max({b.lo.x() - p.x(), p.x() - b.hi.x(), 0.0});
      const double dy = std::max({b.lo.y() - p.y(), p.y() - b.hi.y(), 0.0});
      const bool box_near = dx * dx + dy * dy <= r * r;
      const bool listed = std::binary_search(sorted.begin(), sorted.end(), i);
      EXPECT_EQ(listed, box_near) << "obstacle " << i;
      if (f.distance(i, p) <= r) {
        EXPECT_TRUE(listed) << "missed obstacle " << i;
      }
    }
  }
  EXPECT_GT(total, 2000u);  // the scene is dense enough to exercise the grid
}

TEST_P(FieldTest, NearestMatchesBruteForce) {
  const ObstacleField f = random_field(21, GetParam());
  Rng rng(22);
  int found = 0;
  for (int k = 0; k < 3000; ++k) {
    const Vec3 p = random_point(rng);
    const double max_dist = k % 10 == 0 ? kInf : rng.uniform(0, 8);
    double best = kInf;
    int best_i = -1;
    for (int i = 0; i < static_cast<int>(f.size()); ++i) {
      const double d = f.distance(i, p);
      if (d < best) {
        best = d;
        best_i = i;
      }
    }
    const Nearest n = f.nearest(p, max_dist);
    if (best <= max_dist) {
      ++found;
      EXPECT_EQ(n.obstacle, best_i);
      EXPECT_NEAR(n.distance, best, 1e-12);
      // The closest point lies on that obstacle's surface at that distance.
      EXPECT_NEAR(std::abs(f.distance(best_i, n.closest)), 0.0, 1e-9);
      EXPECT_NEAR((n.closest - p).norm(), std::abs(best), 1e-9);
    } else {
      EXPECT_EQ(n.obstacle, -1);
    }
    // Candidate form over everything equals brute force too.
    std::vector<int> all(f.size());
    for (size_t i = 0; i < all.size(); ++i) all[i] = static_cast<int>(i);
    const Nearest nc = f.nearest(p, all);
    EXPECT_EQ(nc.obstacle, best_i);
    EXPECT_NEAR(nc.distance, best, 1e-12);
  }
  EXPECT_GT(found, 500);
  EXPECT_LT(found, 2500);
}

TEST_P(FieldTest, InContactMatchesBruteForce) {
  const ObstacleField f = random_field(31, GetParam());
  Rng rng(32);
  int contacts = 0;
  for (int k = 0; k < 3000; ++k) {
    const Vec3 p = random_point(rng);
    const double r = k % 20 == 0 ? 0.0 : rng.uniform(0, 4);
    bool brute = false;
    for (int i = 0; i < static_cast<int>(f.size()); ++i) brute = brute || f.distance(i, p) < r;
    EXPECT_EQ(f.in_contact(p, r), brute) << "p " << p.transpose() << " r " << r;
    contacts += brute;
  }
  EXPECT_GT(contacts, 300);
  EXPECT_LT(contacts, 2700);
}

TEST_P(FieldTest, RaycastMatchesBruteForce) {
  const ObstacleField f = random_field(41, GetParam());
  Rng rng(42);
  std::vector<int> cand;
  int hits = 0, inside = 0;
  for (int k = 0; k < 3000; ++k) {
    const Vec3 o = random_point(rng);
    Vec3 d = random_unit(rng);
    if (k % 7 == 0) d = Vec3(d.x(), d.y(), 0).normalized();  // horizontal (sensor rays)
    if (k % 23 == 0) d = Vec3(0, 0, k % 2 ? 1.0 : -1.0);     // vertical
    const double t_max = k % 11 == 0 ? kInf : rng.uniform(0, 60);
    double best = kInf;
    int best_i = -1;
    for (int i = 0; i < static_cast<int>(f.size()); ++i) {
      const double t = f.raycast(i, o, d, t_max);
      if (t < best) {
        best = t;
        best_i = i;
      }
    }
    const RayHit h = f.raycast(o, d, t_max);
    EXPECT_EQ(h.obstacle, best_i) << "k " << k;
    if (best_i >= 0) {
      ++hits;
      inside += best == 0.0;
      EXPECT_NEAR(h.t, best, 1e-12);
    } else {
      EXPECT_EQ(h.t, kInf);
    }
    // Candidates gathered around the segment give the same answer.
    if (t_max != kInf) {
      f.gather(o, t_max, cand);
      const RayHit hc = f.raycast(o, d, t_max, cand);
      EXPECT_EQ(hc.obstacle, best_i);
      EXPECT_EQ(hc.t, h.t);
    }
  }
  EXPECT_GT(hits, 200);
  EXPECT_GT(inside, 10);  // some rays start inside solids (t = 0)
}

INSTANTIATE_TEST_SUITE_P(CellSizes, FieldTest, ::testing::Values(4.0, 1.3, 50.0));

TEST(Field, StartInsideGivesZeroAndObstacleId) {
  ObstacleField f;
  f.add(Cylinder{Vec3(0, 0, 0), 1.0, 2.0});
  const int s = f.add(Sphere{Vec3(10, 0, 1), 1.0});
  f.build();
  const RayHit h = f.raycast(Vec3(10.2, 0, 1), Vec3(-1, 0, 0), 20.0);
  EXPECT_EQ(h.obstacle, s);
  EXPECT_EQ(h.t, 0.0);
  const RayHit h2 = f.raycast(Vec3(5, 0, 1), Vec3(-1, 0, 0), 20.0);
  EXPECT_EQ(h2.obstacle, 0);
  EXPECT_NEAR(h2.t, 4.0, kTol);
  EXPECT_TRUE(f.nearest(Vec3(10.5, 0, 1), 1.0).distance < 0.0);
}

TEST(Field, EmptyFieldWorks) {
  ObstacleField f;
  std::vector<int> out{1, 2, 3};
  // Unbuilt and built empty fields answer "nothing".
  for (int pass = 0; pass < 2; ++pass) {
    f.gather(Vec3(0, 0, 0), 100.0, out);
    EXPECT_TRUE(out.empty());
    EXPECT_EQ(f.nearest(Vec3(0, 0, 0), kInf).obstacle, -1);
    EXPECT_FALSE(f.in_contact(Vec3(0, 0, 0), 10.0));
    EXPECT_FALSE(f.raycast(Vec3(0, 0, 0), Vec3(1, 0, 0), kInf).hit());
    EXPECT_FALSE(f.raycast(Vec3(0, 0, 0), Vec3(1, 0, 0), 10.0, out).hit());
    f.build();
  }
  EXPECT_TRUE(f.empty());
}

TEST(Field, FarOutsideGridFindsNothingNear) {
  ObstacleField f;
  f.add(Sphere{Vec3(0, 0, 0), 1.0});
  f.build();
  std::vector<int> out;
  f.gather(Vec3(1000, 0, 0), 10.0, out);
  EXPECT_TRUE(out.empty());
  f.gather(Vec3(1000, 0, 0), 1000.0, out);
  EXPECT_EQ(out.size(), 1u);
  EXPECT_EQ(f.nearest(Vec3(1000, 0, 0), 10.0).obstacle, -1);
  EXPECT_NEAR(f.nearest(Vec3(1000, 0, 0), kInf).distance, 999.0, kTol);
  const RayHit h = f.raycast(Vec3(1000, 0, 0), Vec3(-1, 0, 0), kInf);
  EXPECT_EQ(h.obstacle, 0);
  EXPECT_NEAR(h.t, 999.0, 1e-9);
}

TEST(Field, RejectsBadInputAndUnbuiltQueries) {
  ObstacleField f;
  EXPECT_THROW(f.add(Cylinder{Vec3(0, 0, 0), -1.0, 2.0}), UserError);
  EXPECT_THROW(f.add(Box{Vec3(0, 0, 0), Vec3(1, 0, 1), 0.0}), UserError);
  EXPECT_THROW(f.add(Sphere{Vec3(0, kInf, 0), 1.0}), UserError);
  EXPECT_THROW(f.add(Sphere{Vec3(0, 0, 0), 1.0}, -0.5), UserError);
  TriangleMesh bad = unit_square();
  bad.triangles.push_back({0, 1, 7});
  EXPECT_THROW(f.add(bad), UserError);
  EXPECT_TRUE(f.empty());
  EXPECT_THROW(f.build(0.0), UserError);
  f.add(Sphere{Vec3(0, 0, 0), 1.0}, 0.5);
  EXPECT_EQ(f.obstacle(0).threat_margin, 0.5);
  EXPECT_EQ(std::string(to_string(f.obstacle(0).kind)), "sphere");
  EXPECT_THROW(f.in_contact(Vec3(0, 0, 0), 1.0), InternalError);  // build() missing
  f.build();
  EXPECT_TRUE(f.in_contact(Vec3(0, 0, 0), 1.0));
  f.clear();
  EXPECT_TRUE(f.empty());
  EXPECT_FALSE(f.in_contact(Vec3(0, 0, 0), 1.0));
}

}  // namespace
}  // namespace coadm::geom
