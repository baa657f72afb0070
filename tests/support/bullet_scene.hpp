// Bullet mirror of an ObstacleField: the reference implementation of ray and
// contact queries that tests cross-check the analytic fast path against, and
// the holder of general shapes. Bullet is built in single precision on
// Debian, so results agree with the analytic path to about 1e-4 m.
#pragma once

#include <memory>

#include "geometry/geometry.hpp"

namespace coadm::geom {

class BulletScene {
 public:
  explicit BulletScene(const ObstacleField& field);
  ~BulletScene();
  BulletScene(const BulletScene&) = delete;
  BulletScene& operator=(const BulletScene&) = delete;

  // Closest hit along o + t d, t in [0, t_max] (d unit).
  RayHit raycast(const Vec3& o, const Vec3& d, double t_max) const;
  // True when a sphere of radius r at p touches any obstacle.
  bool in_contact(const Vec3& p, double r) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace coadm::geom
