// Geometry query throughput in a forest-like field (50 trees over 100 x 30 m):
// a ring of 32 range rays per sensor sweep via the candidate path (gather once,
// then ray tests over the candidates), the field-level grid raycast, the same
// rays through BulletScene and through stock Bullet rayTest, and nearest /
// contact queries. Items are rays (or point queries).
#include <benchmark/benchmark.h>
#include <btBulletCollisionCommon.h>

#include <cmath>
#include <memory>
#include <numbers>
#include <vector>

#include "core/rng.hpp"
#include "support/bullet_scene.hpp"
#include "geometry/geometry.hpp"

namespace {

using coadm::geom::Vec3;

constexpr int kRays = 32;        // rays per ring
constexpr double kRange = 10.0;  // [m]
constexpr int kOrigins = 64;     // sensor positions cycled through

struct Forest {
  coadm::geom::ObstacleField field;
  std::vector<Vec3> origins;  // free-space sensor positions [m]
  std::vector<Vec3> dirs;     // ring of horizontal unit directions

  Forest() {
    coadm::Rng rng(2024);
    for (int i = 0; i < 50; ++i) {
      field.add(coadm::geom::Cylinder{Vec3(rng.uniform(0, 100), rng.uniform(0, 30), 0.0),
                                      rng.uniform(0.15, 0.5), rng.uniform(8, 20)});
    }
    field.build();
    while (static_cast<int>(origins.size()) < kOrigins) {
      const Vec3 p(rng.uniform(5, 95), rng.uniform(2, 28), 1.5);
      if (field.nearest(p, 1.0).obstacle < 0) origins.push_back(p);
    }
    for (int k = 0; k < kRays; ++k) {
      const double a = 2.0 * std::numbers::pi * k / kRays;
      dirs.emplace_back(std::cos(a), std::sin(a), 0.0);
    }
  }
};

const Forest& forest() {
  static const Forest f;
  return f;
}

void BM_RayCandidates(benchmark::State& state) {
  const Forest& f = forest();
  std::vector<int> cand;
  cand.reserve(64);
  size_t i = 0;
  for (auto _ : state) {
    const Vec3& o = f.origins[i++ % kOrigins];
    f.field.gather(o, kRange, cand);
    for (const Vec3& d : f.dirs) {
      auto h = f.field.raycast(o, d, kRange, cand);
      benchmark::DoNotOptimize(h);
    }
  }
  state.SetItemsProcessed(static_cast<int64_t>(state.iterations()) * kRays);
}
BENCHMARK(BM_RayCandidates);

void BM_FieldRaycast(benchmark::State& state) {
  const Forest& f = forest();
  size_t i = 0;
  for (auto _ : state) {
    const Vec3& o = f.origins[i++ % kOrigins];
    for (const Vec3& d : f.dirs) {
      auto h = f.field.raycast(o, d, kRange);
      benchmark::DoNotOptimize(h);
    }
  }
  state.SetItemsProcessed(static_cast<int64_t>(state.iterations()) * kRays);
}
BENCHMARK(BM_FieldRaycast);

void BM_BulletRaycast(benchmark::State& state) {
  const Forest& f = forest();
  const coadm::geom::BulletScene bullet(f.field);
  size_t i = 0;
  for (auto _ : state) {
    const Vec3& o = f.origins[i++ % kOrigins];
    for (const Vec3& d : f.dirs) {
      auto h = bullet.raycast(o, d, kRange);
      benchmark::DoNotOptimize(h);
    }
  }
  state.SetItemsProcessed(static_cast<int64_t>(state.iterations()) * kRays);
}
BENCHMARK(BM_BulletRaycast);

// Stock Bullet for comparison: rayTest with ClosestRayResultCallback on the
// same trees as btCylinderShapeZ (Bullet's approximate convex cast; BulletScene
// replaces it for convex shapes by an exact GJK ray cast, see bullet_scene.cpp).
void BM_BulletStockRayTest(benchmark::State& state) {
  const Forest& f = forest();
  btDefaultCollisionConfiguration config;
  btCollisionDispatcher dispatcher(&config);
  btDbvtBroadphase broadphase;
  btCollisionWorld world(&dispatcher, &broadphase, &config);
  std::vector<std::unique_ptr<btCylinderShapeZ>> shapes;
  std::vector<std::unique_ptr<btCollisionObject>> objects;
  for (const auto& c : f.field.cylinders()) {
    const auto r = static_cast<btScalar>(c.radius), hh = static_cast<btScalar>(0.5 * c.height);
    shapes.push_back(std::make_unique<btCylinderShapeZ>(btVector3(r, r, hh)));
    shapes.back()->setMargin(0);
    objects.push_back(std::make_unique<btCollisionObject>());
    btTransform tf;
    tf.setIdentity();
    tf.setOrigin(btVector3(static_cast<btScalar>(c.base.x()), static_cast<btScalar>(c.base.y()),
                           static_cast<btScalar>(c.base.z() + 0.5 * c.height)));
    objects.back()->setWorldTransform(tf);
    objects.back()->setCollisionShape(shapes.back().get());
    world.addCollisionObject(objects.back().get());
  }
  auto bt = [](const Vec3& v) {
    return btVector3(static_cast<btScalar>(v.x()), static_cast<btScalar>(v.y()),
                     static_cast<btScalar>(v.z()));
  };
  size_t i = 0;
  for (auto _ : state) {
    const Vec3& o = f.origins[i++ % kOrigins];
    for (const Vec3& d : f.dirs) {
      const btVector3 from = bt(o), to = bt(o + kRange * d);
      btCollisionWorld::ClosestRayResultCallback cb(from, to);
      world.rayTest(from, to, cb);
      benchmark::DoNotOptimize(cb.m_closestHitFraction);
    }
  }
  state.SetItemsProcessed(static_cast<int64_t>(state.iterations()) * kRays);
  for (auto& o : objects) world.removeCollisionObject(o.get());
}
BENCHMARK(BM_BulletStockRayTest);

// Query points spread over the forest at several heights.
std::vector<Vec3> query_points() {
  coadm::Rng rng(7);
  std::vector<Vec3> p;
  for (int k = 0; k < 256; ++k)
    p.emplace_back(rng.uniform(0, 100), rng.uniform(0, 30), rng.uniform(0, 10));
  return p;
}

void BM_Nearest(benchmark::State& state) {
  const Forest& f = forest();
  const std::vector<Vec3> pts = query_points();
  size_t i = 0;
  for (auto _ : state) {
    auto n = f.field.nearest(pts[i++ % pts.size()], 5.0);
    benchmark::DoNotOptimize(n);
  }
  state.SetItemsProcessed(static_cast<int64_t>(state.iterations()));
}
BENCHMARK(BM_Nearest);

void BM_InContact(benchmark::State& state) {
  const Forest& f = forest();
  const std::vector<Vec3> pts = query_points();
  size_t i = 0;
  for (auto _ : state) {
    bool c = f.field.in_contact(pts[i++ % pts.size()], 0.5);
    benchmark::DoNotOptimize(c);
  }
  state.SetItemsProcessed(static_cast<int64_t>(state.iterations()));
}
BENCHMARK(BM_InContact);

}  // namespace

BENCHMARK_MAIN();
