// Cross-check of the analytic fast path (ObstacleField) against Bullet on
// random seeded scenes: ray hits and distances, and sphere contact.
#include "geometry/bullet_scene.hpp"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <array>
#include <cmath>
#include <cstdio>

#include "core/rng.hpp"
#include "geometry/geometry.hpp"

namespace coadm::geom {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kTolT = 1e-3;  // [m] agreement of hit distances (Bullet is float)

Vec3 random_unit(Rng& rng) {
  return Vec3(rng.normal(), rng.normal(), rng.normal()).normalized();
}

// Mixed scene over [0, 40] x [0, 30]: cylinders, yawed boxes, spheres and a
// bumpy heightfield patch of 50 triangles.
ObstacleField random_scene(uint64_t seed) {
  Rng rng(seed);
  ObstacleField f;
  for (int i = 0; i < 20; ++i) {
    f.add(Cylinder{Vec3(rng.uniform(0, 40), rng.uniform(0, 30), rng.uniform(-0.5, 0.5)),
                   rng.uniform(0.2, 1.5), rng.uniform(1, 8)});
  }
  for (int i = 0; i < 15; ++i) {
    f.add(Box{Vec3(rng.uniform(0, 40), rng.uniform(0, 30), rng.uniform(0, 3)),
              Vec3(rng.uniform(0.2, 3), rng.uniform(0.2, 2), rng.uniform(0.2, 1.5)),
              rng.uniform(-3.2, 3.2)});
  }
  for (int i = 0; i < 15; ++i) {
    f.add(Sphere{Vec3(rng.uniform(0, 40), rng.uniform(0, 30), rng.uniform(0, 5)),
                 rng.uniform(0.2, 2)});
  }
  TriangleMesh m;
  const double x0 = rng.uniform(0, 30), y0 = rng.uniform(0, 20);
  constexpr int n = 6;  // 6 x 6 vertices -> 50 triangles, 1.5 m spacing
  for (int j = 0; j < n; ++j) {
    for (int i = 0; i < n; ++i) {
      m.vertices.emplace_back(x0 + 1.5 * i, y0 + 1.5 * j, rng.uniform(0, 1.2));
    }
  }
  for (int j = 0; j + 1 < n; ++j) {
    for (int i = 0; i + 1 < n; ++i) {
      const int a = j * n + i, b = a + 1, c = a + n + 1, d = a + n;
      m.triangles.push_back({a, b, c});
      m.triangles.push_back({a, c, d});
    }
  }
  f.add(std::move(m));
  f.build();
  return f;
}

Vec3 random_point(Rng& rng) {
  return Vec3(rng.uniform(-5, 45), rng.uniform(-5, 35), rng.uniform(-1, 8));
}

// A random point of obstacle i's bounding box, to aim rays at.
Vec3 point_in_bounds(const ObstacleField& f, int i, Rng& rng) {
  const Aabb& b = f.obstacle(i).bounds;
  return Vec3(rng.uniform(b.lo.x(), b.hi.x()), rng.uniform(b.lo.y(), b.hi.y()),
              rng.uniform(b.lo.z(), b.hi.z()));
}

// True when the ray is within about 1e-3 m of an edge or tangency, or meets a
// surface at a grazing angle: laterally shifted copies disagree with it.
bool near_edge(const ObstacleField& f, const Vec3& o, const Vec3& d, double t_max,
               const RayHit& h) {
  const Vec3 u = d.unitOrthogonal(), v = d.cross(u);
  for (const Vec3& s : {u, Vec3(-u), v, Vec3(-v)}) {
    const RayHit hs = f.raycast(o + 1e-3 * s, d, t_max);
    if (hs.hit() != h.hit()) return true;
    if (h.hit() && std::abs(hs.t - h.t) > 0.01) return true;
  }
  // A hit close to the end of the segment may fall either side of it in float.
  return h.hit() && h.t > t_max - kTolT;
}

class BulletCrossCheck : public ::testing::TestWithParam<uint64_t> {};

TEST_P(BulletCrossCheck, RaysAgree) {
  const ObstacleField f = random_scene(GetParam());
  const BulletScene bullet(f);
  Rng rng(GetParam() + 1000);
  constexpr int kRays = 2500;
  int tested = 0, hits = 0, excluded = 0, id_mismatch = 0, inside = 0;
  std::array<int, 4> kind_hits{};  // per ShapeKind
  double max_err = 0.0;
  while (tested < kRays) {
    const Vec3 o = random_point(rng);
    const double dist = f.nearest(o, kInf).distance;
    if (dist < -1e-3) {
      // Starting inside a solid: both report a hit at t = 0.
      ++inside;
      const Vec3 d = random_unit(rng);
      EXPECT_EQ(f.raycast(o, d, 10.0).t, 0.0);
      EXPECT_LE(bullet.raycast(o, d, 10.0).t, kTolT) << "o " << o.transpose();
      continue;
    }
    if (dist < 1e-3) continue;  // on a surface: ambiguous
    ++tested;
    // Half the rays aim at a random obstacle, the rest go anywhere.
    Vec3 d = random_unit(rng);
    if (tested % 2 == 0) {
      const Vec3 target = point_in_bounds(f, static_cast<int>(rng.below(f.size())), rng);
      if ((target - o).norm() > 1e-6) d = (target - o).normalized();
    }
    const double t_max = rng.uniform(2, 60);
    const RayHit fast = f.raycast(o, d, t_max);
    const RayHit ref = bullet.raycast(o, d, t_max);
    if (fast.hit() != ref.hit() || (fast.hit() && std::abs(fast.t - ref.t) > kTolT)) {
      if (near_edge(f, o, d, t_max, fast)) {
        ++excluded;
        continue;
      }
    }
    ASSERT_EQ(fast.hit(), ref.hit()) << "o " << o.transpose() << " d " << d.transpose() << " t_max "
                                     << t_max << " fast t " << fast.t << " bullet t " << ref.t;
    if (!fast.hit()) continue;
    ++hits;
    ++kind_hits[static_cast<size_t>(f.obstacle(fast.obstacle).kind)];
    EXPECT_NEAR(fast.t, ref.t, kTolT) << "o " << o.transpose() << " d " << d.transpose();
    max_err = std::max(max_err, std::abs(fast.t - ref.t));
    // The same obstacle, unless two surfaces coincide within tolerance.
    if (fast.obstacle != ref.obstacle) {
      ++id_mismatch;
      EXPECT_NEAR(f.raycast(ref.obstacle, o, d, t_max), fast.t, kTolT);
    }
  }
  RecordProperty("hits", hits);
  RecordProperty("excluded", excluded);
  std::printf("rays %d hits %d excluded %d id_mismatch %d max |dt| %.3g m, inside %d\n", tested,
              hits, excluded, id_mismatch, max_err, inside);
  EXPECT_GT(inside, 20);
  for (int k : kind_hits) EXPECT_GT(k, 20);  // every shape kind, the mesh included, is hit
  EXPECT_GT(hits, kRays / 3);                // the scene is hit often enough to mean something
  EXPECT_LE(excluded, kRays / 100);          // grazing exclusions stay rare
  EXPECT_LE(id_mismatch, 5);
}

TEST_P(BulletCrossCheck, ContactAgrees) {
  const ObstacleField f = random_scene(GetParam());
  const BulletScene bullet(f);
  Rng rng(GetParam() + 2000);
  constexpr int kPoints = 3000;
  int contacts = 0, ambiguous = 0;
  for (int k = 0; k < kPoints; ++k) {
    const Vec3 p = random_point(rng);
    const double dist = f.nearest(p, kInf).distance;
    // Half the radii straddle the distance to the nearest surface.
    const double r =
        k % 2 == 0 ? rng.uniform(0.05, 3.0) : std::max(0.05, dist + rng.uniform(-0.1, 0.1));
    const bool fast = f.in_contact(p, r);
    EXPECT_EQ(fast, dist < r);
    if (std::abs(dist - r) < 1e-3) {
      ++ambiguous;
      continue;
    }
    EXPECT_EQ(fast, bullet.in_contact(p, r))
        << "p " << p.transpose() << " r " << r << " distance " << dist;
    contacts += fast;
  }
  std::printf("points %d contacts %d ambiguous %d\n", kPoints, contacts, ambiguous);
  EXPECT_GT(contacts, kPoints / 5);
  EXPECT_LT(contacts, kPoints * 4 / 5);
  EXPECT_LE(ambiguous, kPoints / 50);
}

INSTANTIATE_TEST_SUITE_P(Seeds, BulletCrossCheck, ::testing::Values(1u, 2u, 3u));

TEST(BulletScene, EmptySceneAndKnownHit) {
  ObstacleField empty;
  empty.build();
  const BulletScene none(empty);
  EXPECT_FALSE(none.raycast(Vec3(0, 0, 0), Vec3(1, 0, 0), 100.0).hit());
  EXPECT_FALSE(none.in_contact(Vec3(0, 0, 0), 10.0));

  ObstacleField f;
  f.add(Sphere{Vec3(0, 0, 0), 1.0});
  const int cyl = f.add(Cylinder{Vec3(10, 0, -1), 0.5, 2.0});
  f.build();
  const BulletScene b(f);
  const RayHit h = b.raycast(Vec3(5, 0, 0), Vec3(1, 0, 0), kInf);  // infinite ray
  EXPECT_EQ(h.obstacle, cyl);
  EXPECT_NEAR(h.t, 4.5, 1e-4);
  EXPECT_FALSE(b.raycast(Vec3(5, 0, 0), Vec3(1, 0, 0), 4.4).hit());
  EXPECT_TRUE(b.in_contact(Vec3(0, 0, 1.5), 0.6));
  EXPECT_FALSE(b.in_contact(Vec3(0, 0, 1.5), 0.4));
}

}  // namespace
}  // namespace coadm::geom
