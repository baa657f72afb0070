// Cross-check of the analytic fast path (ObstacleField) against Bullet on
// random seeded scenes: ray hits and distances, and sphere contact. Rays are
// checked twice: tightly against BulletScene (Bullet's broadphase and shapes,
// exact convex ray cast) and statistically against Bullet's stock rayTest.
#include "support/bullet_scene.hpp"

#include <BulletCollision/NarrowPhaseCollision/btRaycastCallback.h>
#include <btBulletCollisionCommon.h>
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdio>
#include <memory>
#include <vector>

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

// The field mirrored into a plain btCollisionWorld, queried only through
// Bullet's stock btCollisionWorld::rayTest (no code of BulletScene involved).
class StockBulletWorld {
 public:
  // Collision margin of boxes and cylinders [m]. Bullet keeps their outer
  // size and rounds edges with this radius. 0.01 measured best for the GJK
  // ray cast (worst p99 |dt| over seeds 1..40: 0.04 (Bullet's default) ->
  // 17 mm, 0.02 -> 6.7 mm, 0.01 -> 4.7 mm); with margin 0 Bullet's GJK misses
  // hits: hit/miss disagree on up to 5.6 % of the rays (p99 |dt| 95 mm).
  static constexpr btScalar kMargin = 0.01f;

  explicit StockBulletWorld(const ObstacleField& f) {
    for (int id = 0; id < static_cast<int>(f.size()); ++id) {
      const Obstacle& ob = f.obstacle(id);
      extent_.extend(ob.bounds);
      const size_t k = static_cast<size_t>(ob.shape_index);
      switch (ob.kind) {
        case ShapeKind::kCylinder: {  // Bullet cylinders are centred on their origin
          const Cylinder& c = f.cylinders()[k];
          const btVector3 half(bt(Vec3(c.radius, c.radius, 0.5 * c.height)));
          add(std::make_unique<btCylinderShapeZ>(half), c.base + Vec3(0, 0, 0.5 * c.height), 0.0,
              id);
          break;
        }
        case ShapeKind::kBox: {
          const Box& b = f.boxes()[k];
          add(std::make_unique<btBoxShape>(bt(b.half_extent)), b.center, b.yaw, id);
          break;
        }
        case ShapeKind::kSphere: {  // a point with margin = radius in Bullet
          const Sphere& s = f.spheres()[k];
          add(std::make_unique<btSphereShape>(static_cast<btScalar>(s.radius)), s.center, 0.0, id);
          break;
        }
        case ShapeKind::kMesh: {
          const TriangleMesh& m = f.meshes()[k];
          auto tm = std::make_unique<btTriangleMesh>();
          for (const auto& t : m.triangles) {
            tm->addTriangle(bt(m.vertices[static_cast<size_t>(t[0])]),
                            bt(m.vertices[static_cast<size_t>(t[1])]),
                            bt(m.vertices[static_cast<size_t>(t[2])]));
          }
          add(std::make_unique<btBvhTriangleMeshShape>(tm.get(), true), Vec3::Zero(), 0.0, id);
          meshes_.push_back(std::move(tm));
          break;
        }
      }
    }
    world_.updateAabbs();
  }
  ~StockBulletWorld() {
    for (auto& o : objects_) world_.removeCollisionObject(o.get());
  }
  StockBulletWorld(const StockBulletWorld&) = delete;
  StockBulletWorld& operator=(const StockBulletWorld&) = delete;

  // Closest hit of o + t d, t in [0, t_max], by rayTest with the GJK convex
  // cast (btGjkConvexCast). The default btSubsimplexConvexCast is worse (with
  // margin 0: worst p99 |dt| 41 mm over seeds 1..40, and it reports hits on
  // rays that pass up to 0.39 m from a surface when it runs out of iterations).
  RayHit raycast(const Vec3& o, const Vec3& d, double t_max) const {
    const double reach =
        (o - 0.5 * (extent_.lo + extent_.hi)).norm() + 0.5 * (extent_.hi - extent_.lo).norm() + 1.0;
    const double len = std::min(t_max, reach);
    const btVector3 from = bt(o), to = bt(o + len * d);
    btCollisionWorld::ClosestRayResultCallback cb(from, to);
    cb.m_flags |= btTriangleRaycastCallback::kF_UseGjkConvexCastRaytest;
    world_.rayTest(from, to, cb);
    RayHit h;
    if (cb.hasHit()) {
      h.t = static_cast<double>(cb.m_closestHitFraction) * len;
      h.obstacle = cb.m_collisionObject->getUserIndex();
    }
    return h;
  }

 private:
  static btVector3 bt(const Vec3& v) {
    return btVector3(static_cast<btScalar>(v.x()), static_cast<btScalar>(v.y()),
                     static_cast<btScalar>(v.z()));
  }
  void add(std::unique_ptr<btCollisionShape> shape, const Vec3& origin, double yaw, int id) {
    if (shape->getShapeType() != SPHERE_SHAPE_PROXYTYPE && shape->isConvex())
      shape->setMargin(kMargin);
    auto obj = std::make_unique<btCollisionObject>();
    btTransform tf;
    tf.setIdentity();
    tf.setOrigin(bt(origin));
    tf.setRotation(btQuaternion(btVector3(0, 0, 1), static_cast<btScalar>(yaw)));
    obj->setWorldTransform(tf);
    obj->setCollisionShape(shape.get());
    obj->setUserIndex(id);
    world_.addCollisionObject(obj.get());
    shapes_.push_back(std::move(shape));
    objects_.push_back(std::move(obj));
  }

  btDefaultCollisionConfiguration config_;
  btCollisionDispatcher dispatcher_{&config_};
  btDbvtBroadphase broadphase_;
  btCollisionWorld world_{&dispatcher_, &broadphase_, &config_};
  std::vector<std::unique_ptr<btTriangleMesh>> meshes_;
  std::vector<std::unique_ptr<btCollisionShape>> shapes_;
  std::vector<std::unique_ptr<btCollisionObject>> objects_;
  Aabb extent_;
};

// The fast path against Bullet's own ray test. Bullet's GJK convex cast stops
// once within 1 mm of the surface (so it reports t short by ~1 mm / cos of the
// incidence angle), gives up after 32 iterations at grazing angles (a miss, or
// a hit on a farther obstacle) and rounds box and cylinder edges by the
// margin, so the check is statistical. Rays starting inside a solid are left
// out: Bullet's convex casts do not report them. Measured with this sampling,
// seeds 1..40 (worst seed; seeds 1, 2, 3 in brackets), |dt| over the rays
// where both hit the same obstacle:
//   mean |dt|     0.52 mm   (0.33, 0.29, 0.35 mm)       bound 1.0 mm
//   median |dt|   0.098 mm  (0.091, 0.071, 0.086 mm)    bound 0.3 mm
//   p99 |dt|      4.7 mm    (4.3, 3.0, 4.1 mm)          bound 10 mm
//   hit agreement 99.88 %   (100, 99.96, 99.92 %)       bound 99.5 %
//   same obstacle 99.73 %   (100, 99.91, 99.73 %)       bound 99.0 %
// Sensitivity: cylinder radii off by 1 mm in the mirror fail the median bound
// (0.8 mm); off by 2 mm also the mean (1.6 mm) and, on seed 3, p99 (10.8 mm).
TEST_P(BulletCrossCheck, StockRayTestAgrees) {
  const ObstacleField f = random_scene(GetParam());
  const StockBulletWorld bullet(f);
  Rng rng(GetParam() + 3000);
  constexpr int kRays = 2500;
  int tested = 0, agree = 0, both = 0, fast_only = 0, bullet_only = 0;
  std::vector<double> err;  // |t_fast - t_bullet| where both hit the same obstacle [m]
  while (tested < kRays) {
    const Vec3 o = random_point(rng);
    if (f.nearest(o, kInf).distance < 1e-3) continue;  // inside or on a surface
    ++tested;
    Vec3 d = random_unit(rng);
    if (tested % 2 == 0) {
      const Vec3 target = point_in_bounds(f, static_cast<int>(rng.below(f.size())), rng);
      if ((target - o).norm() > 1e-6) d = (target - o).normalized();
    }
    const double t_max = rng.uniform(2, 60);
    const RayHit fast = f.raycast(o, d, t_max);
    const RayHit ref = bullet.raycast(o, d, t_max);
    agree += fast.hit() == ref.hit();
    fast_only += fast.hit() && !ref.hit();
    bullet_only += !fast.hit() && ref.hit();
    if (fast.hit() && ref.hit()) {
      ++both;
      if (fast.obstacle == ref.obstacle) err.push_back(std::abs(fast.t - ref.t));
    }
  }
  ASSERT_GT(static_cast<int>(err.size()), kRays / 3);  // enough hits for the statistics
  double mean = 0.0;
  for (double e : err) mean += e;
  mean /= static_cast<double>(err.size());
  auto quantile = [&err](double q) {
    const auto k = static_cast<std::ptrdiff_t>(q * static_cast<double>(err.size() - 1));
    std::nth_element(err.begin(), err.begin() + k, err.end());
    return err[static_cast<size_t>(k)];
  };
  const double median = quantile(0.5), p99 = quantile(0.99);
  const double hit_agree = static_cast<double>(agree) / tested;
  const double same_obstacle = static_cast<double>(err.size()) / both;
  std::printf(
      "stock rayTest: rays %d hit agreement %.4f (fast only %d, bullet only %d) same obstacle "
      "%.4f of %d, |dt| mean %.3g median %.3g p99 %.3g m\n",
      tested, hit_agree, fast_only, bullet_only, same_obstacle, both, mean, median, p99);
  EXPECT_LT(mean, 1.0e-3);
  EXPECT_LT(median, 3.0e-4);
  EXPECT_LT(p99, 1.0e-2);
  EXPECT_GT(hit_agree, 0.995);
  EXPECT_GT(same_obstacle, 0.99);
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
