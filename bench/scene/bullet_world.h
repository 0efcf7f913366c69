// The referee: the scene as static Bullet triangle meshes (BVH), and the UAV as a sphere.
// The ground truth for collisions; planners never see it.
#pragma once

#include <memory>

#include "scene/scene.h"

namespace nbv {

class BulletWorld {
 public:
  explicit BulletWorld(const SceneDescription& scene);
  ~BulletWorld();
  BulletWorld(const BulletWorld&) = delete;
  BulletWorld& operator=(const BulletWorld&) = delete;

  // True when a sphere of `radius` swept from a to b touches any scene triangle.
  bool sweepHits(const Vec3& a, const Vec3& b, double radius) const;
  // True when a sphere of `radius` at p overlaps any scene triangle.
  bool overlaps(const Vec3& p, double radius) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace nbv
