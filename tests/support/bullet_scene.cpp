// Bullet mirror of an ObstacleField (reference for ray and contact queries).
//
// Rays: Bullet's broadphase finds the objects along the ray. Triangle meshes
// use Bullet's own (exact) triangle ray test. Bullet's ray test for convex
// shapes is approximate (hard-coded tolerances, 32 iterations in float). On
// the random scenes of bullet_scene_test (seeds 1..40, worst seed): the
// default btSubsimplexConvexCast (margin 0) has p99 |dt| 41 mm and reports
// false hits up to 0.39 m off a surface; with kF_UseGjkConvexCastRaytest
// (btGjkConvexCast), which stops 1 mm short of the surface, hit/miss disagree
// on up to 5.6 % of the rays at margin 0, and at margin 0.01 (rounded edges)
// p99 |dt| is 4.7 mm, max 0.15 m. The test StockRayTestAgrees checks the fast
// path against that stock ray test statistically. Convex objects are
// therefore cast here with a GJK ray cast (van den Bergen 2004) in double
// precision over Bullet's own support mapping of each shape and its world
// transform, which agrees with exact geometry to ~1e-6 m.
// Contacts use Bullet's contactTest unchanged.
#include "support/bullet_scene.hpp"

#include <btBulletCollisionCommon.h>

#include <Eigen/Dense>
#include <array>
#include <cmath>
#include <limits>
#include <memory>
#include <vector>

namespace coadm::geom {

namespace {

btVector3 bt(const Vec3& v) {
  return btVector3(static_cast<btScalar>(v.x()), static_cast<btScalar>(v.y()),
                   static_cast<btScalar>(v.z()));
}

Vec3 eig(const btVector3& v) {
  return Vec3(v.x(), v.y(), v.z());
}

// Support point of a convex collision object in world direction dir (double).
Vec3 support(const btCollisionObject& obj, const Vec3& dir) {
  const btTransform& tf = obj.getWorldTransform();
  const btMatrix3x3& b = tf.getBasis();
  Eigen::Matrix3d r;
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) r(i, j) = b[i][j];
  }
  const Vec3 local = r.transpose() * dir.normalized();
  const auto* shape = static_cast<const btConvexShape*>(obj.getCollisionShape());
  return r * eig(shape->localGetSupportingVertex(bt(local))) + eig(tf.getOrigin());
}

// Closest point to the origin of the simplex conv(y); keeps in keep[] the
// vertices of the face that holds it. Brute force over all faces (at most 15),
// which is robust and plenty fast for a reference implementation.
Vec3 closest_on_simplex(const std::array<Vec3, 4>& y, int n, std::array<bool, 4>& keep) {
  double best2 = std::numeric_limits<double>::infinity();
  Vec3 best = Vec3::Zero();
  for (int mask = 1; mask < (1 << n); ++mask) {
    int idx[4], m = 0;
    for (int i = 0; i < n; ++i) {
      if (mask & (1 << i)) idx[m++] = i;
    }
    // Affine projection: minimise |y0 + E mu|^2, lambda = (1 - sum mu, mu).
    const Vec3& y0 = y[static_cast<size_t>(idx[0])];
    double lambda[4] = {1.0, 0.0, 0.0, 0.0};
    if (m > 1) {
      Eigen::Matrix<double, 3, Eigen::Dynamic> e(3, m - 1);
      for (int j = 1; j < m; ++j) e.col(j - 1) = y[static_cast<size_t>(idx[j])] - y0;
      const Eigen::MatrixXd g = e.transpose() * e;
      const Eigen::VectorXd rhs = -e.transpose() * y0;
      Eigen::FullPivLU<Eigen::MatrixXd> lu(g);
      lu.setThreshold(1e-12);
      if (!lu.isInvertible()) continue;  // degenerate face
      const Eigen::VectorXd mu = lu.solve(rhs);
      lambda[0] = 1.0 - mu.sum();
      for (int j = 1; j < m; ++j) lambda[j] = mu(j - 1);
    }
    bool inside = true;
    for (int j = 0; j < m; ++j) inside = inside && lambda[j] >= -1e-12;
    if (!inside) continue;
    Vec3 v = Vec3::Zero();
    for (int j = 0; j < m; ++j) v += lambda[j] * y[static_cast<size_t>(idx[j])];
    if (v.squaredNorm() < best2) {
      best2 = v.squaredNorm();
      best = v;
      keep = {false, false, false, false};
      for (int j = 0; j < m; ++j) keep[static_cast<size_t>(idx[j])] = lambda[j] > 1e-12 || m == 1;
    }
  }
  return best;
}

// GJK ray cast (van den Bergen, "Ray casting against general convex objects",
// 2004, Algorithm 1) of o + t d, t in [0, t_max], against a convex object.
// Returns the entry t (0 when o is inside) or infinity.
double gjk_raycast(const btCollisionObject& obj, const Vec3& o, const Vec3& d, double t_max) {
  constexpr double kEps2 = 1e-14;  // |v|^2 at which x is on the surface [m^2]
  double lambda = 0.0;
  Vec3 x = o;
  Vec3 v = x - eig(obj.getWorldTransform().getOrigin());  // any point inside
  std::array<Vec3, 4> pts;                                // simplex vertices as points of the shape
  int n = 0;
  for (int iter = 0; iter < 256; ++iter) {
    if (v.squaredNorm() <= kEps2) return lambda;
    const Vec3 p = support(obj, v);
    const Vec3 w = x - p;
    const double vw = v.dot(w);
    if (vw > 0.0) {
      // v separates x from the shape: advance along the ray or miss.
      const double vr = v.dot(d);
      if (vr >= 0.0) return std::numeric_limits<double>::infinity();
      lambda -= vw / vr;
      if (lambda > t_max) return std::numeric_limits<double>::infinity();
      x = o + lambda * d;
    } else if (v.squaredNorm() - vw <= 1e-12 * v.squaredNorm()) {
      // No progress: x is as close as it gets (curved surface, roundoff).
      return v.squaredNorm() <= 1e-10 ? lambda : std::numeric_limits<double>::infinity();
    }
    // Add p (dropping a duplicate) and reduce to the face closest to the origin.
    bool dup = false;
    for (int i = 0; i < n; ++i)
      dup = dup || (pts[static_cast<size_t>(i)] - p).squaredNorm() < 1e-24;
    if (!dup && n < 4) pts[static_cast<size_t>(n++)] = p;
    std::array<Vec3, 4> y;
    for (int i = 0; i < n; ++i) y[static_cast<size_t>(i)] = x - pts[static_cast<size_t>(i)];
    std::array<bool, 4> keep{};
    v = closest_on_simplex(y, n, keep);
    int m = 0;
    for (int i = 0; i < n; ++i) {
      if (keep[static_cast<size_t>(i)]) pts[static_cast<size_t>(m++)] = pts[static_cast<size_t>(i)];
    }
    n = m;
    if (n == 4) return lambda;  // the tetrahedron encloses x
  }
  return v.squaredNorm() <= 1e-10 ? lambda : std::numeric_limits<double>::infinity();
}

// Closest ray hit among non-convex objects (meshes); convex objects that the
// broadphase finds along the ray are collected for the GJK ray cast instead.
struct MeshRayCallback : btCollisionWorld::ClosestRayResultCallback {
  using ClosestRayResultCallback::ClosestRayResultCallback;
  mutable std::vector<const btCollisionObject*> convex;
  bool needsCollision(btBroadphaseProxy* proxy) const override {
    if (!ClosestRayResultCallback::needsCollision(proxy)) return false;
    const auto* obj = static_cast<const btCollisionObject*>(proxy->m_clientObject);
    if (obj->getCollisionShape()->isConvex()) {
      convex.push_back(obj);
      return false;
    }
    return true;
  }
};

// Records whether any contact point penetrates (distance < 0).
struct PenetrationCallback : btCollisionWorld::ContactResultCallback {
  bool touching = false;
  btScalar addSingleResult(btManifoldPoint& cp, const btCollisionObjectWrapper*, int, int,
                           const btCollisionObjectWrapper*, int, int) override {
    if (cp.getDistance() < 0) touching = true;
    return 0;
  }
};

}  // namespace

struct BulletScene::Impl {
  btDefaultCollisionConfiguration config;
  btCollisionDispatcher dispatcher{&config};
  btDbvtBroadphase broadphase;
  btCollisionWorld world{&dispatcher, &broadphase, &config};

  std::vector<std::unique_ptr<btTriangleMesh>> meshes;
  std::vector<std::unique_ptr<btCollisionShape>> shapes;
  std::vector<std::unique_ptr<btCollisionObject>> objects;
  Aabb extent;  // of all obstacles, to bound infinite rays

  ~Impl() {
    for (auto& o : objects) world.removeCollisionObject(o.get());
  }

  // Adds shape at pose (origin, yaw) as obstacle id.
  void add(std::unique_ptr<btCollisionShape> shape, const Vec3& origin, double yaw, int id) {
    shape->setMargin(0);  // exact geometry (cylinder/box shrink their core to match)
    auto obj = std::make_unique<btCollisionObject>();
    btTransform tf;
    tf.setIdentity();
    tf.setOrigin(bt(origin));
    tf.setRotation(btQuaternion(btVector3(0, 0, 1), static_cast<btScalar>(yaw)));
    obj->setWorldTransform(tf);
    obj->setCollisionShape(shape.get());
    obj->setUserIndex(id);
    world.addCollisionObject(obj.get());
    shapes.push_back(std::move(shape));
    objects.push_back(std::move(obj));
  }
};

BulletScene::BulletScene(const ObstacleField& field) : impl_(std::make_unique<Impl>()) {
  for (int id = 0; id < static_cast<int>(field.size()); ++id) {
    const Obstacle& ob = field.obstacle(id);
    impl_->extent.extend(ob.bounds);
    const size_t k = static_cast<size_t>(ob.shape_index);
    switch (ob.kind) {
      case ShapeKind::kCylinder: {
        // Bullet cylinders are centred on their origin.
        const Cylinder& c = field.cylinders()[k];
        const btScalar r = static_cast<btScalar>(c.radius);
        const btScalar hh = static_cast<btScalar>(0.5 * c.height);
        impl_->add(std::make_unique<btCylinderShapeZ>(btVector3(r, r, hh)),
                   c.base + Vec3(0.0, 0.0, 0.5 * c.height), 0.0, id);
        break;
      }
      case ShapeKind::kBox: {
        const Box& b = field.boxes()[k];
        impl_->add(std::make_unique<btBoxShape>(bt(b.half_extent)), b.center, b.yaw, id);
        break;
      }
      case ShapeKind::kSphere: {
        const Sphere& s = field.spheres()[k];
        impl_->add(std::make_unique<btSphereShape>(static_cast<btScalar>(s.radius)), s.center, 0.0,
                   id);
        break;
      }
      case ShapeKind::kMesh: {
        const TriangleMesh& m = field.meshes()[k];
        auto tm = std::make_unique<btTriangleMesh>(/*use32bitIndices=*/true,
                                                   /*use4componentVertices=*/false);
        for (const auto& t : m.triangles) {
          tm->addTriangle(bt(m.vertices[static_cast<size_t>(t[0])]),
                          bt(m.vertices[static_cast<size_t>(t[1])]),
                          bt(m.vertices[static_cast<size_t>(t[2])]));
        }
        auto shape = std::make_unique<btBvhTriangleMeshShape>(tm.get(),
                                                              /*useQuantizedAabbCompression=*/true);
        impl_->meshes.push_back(std::move(tm));
        impl_->add(std::move(shape), Vec3::Zero(), 0.0, id);
        break;
      }
    }
  }
  impl_->world.updateAabbs();
}

BulletScene::~BulletScene() = default;

RayHit BulletScene::raycast(const Vec3& o, const Vec3& d, double t_max) const {
  RayHit out;
  if (impl_->objects.empty() || !(t_max >= 0.0)) return out;
  // Bullet needs a finite segment: stop an infinite ray past the scene.
  const Aabb& e = impl_->extent;
  const double reach = (o - 0.5 * (e.lo + e.hi)).norm() + 0.5 * (e.hi - e.lo).norm() + 1.0;
  const double len = std::min(t_max, reach);
  const btVector3 from = bt(o), to = bt(o + len * d);
  MeshRayCallback cb(from, to);
  impl_->world.rayTest(from, to, cb);
  if (cb.hasHit()) {
    out.t = static_cast<double>(cb.m_closestHitFraction) * len;
    out.obstacle = cb.m_collisionObject->getUserIndex();
  }
  for (const btCollisionObject* obj : cb.convex) {
    const double t = gjk_raycast(*obj, o, d, std::min(len, out.t));
    if (t < out.t || (t == out.t && obj->getUserIndex() < out.obstacle)) {
      out.t = t;
      out.obstacle = obj->getUserIndex();
    }
  }
  return out;
}

bool BulletScene::in_contact(const Vec3& p, double r) const {
  if (impl_->objects.empty() || !(r >= 0.0)) return false;
  btSphereShape probe(static_cast<btScalar>(r));
  btCollisionObject obj;
  btTransform tf;
  tf.setIdentity();
  tf.setOrigin(bt(p));
  obj.setWorldTransform(tf);
  obj.setCollisionShape(&probe);
  PenetrationCallback cb;
  impl_->world.contactTest(&obj, cb);
  return cb.touching;
}

}  // namespace coadm::geom
