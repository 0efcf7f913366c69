// Viewpoints for rendered datasets: an inspection route around the vessel at several heights plus
// random poses in the workspace, every one free for the UAV sphere (the Bullet referee) and outside
// every closed object (a sphere inside a hull touches no triangle, so the referee alone would
// accept it).
#pragma once

#include <nbv/types.h>

#include <cstdint>
#include <optional>
#include <vector>

#include "scene/bullet_world.h"
#include "scene/embree_scene.h"
#include "scene/scene.h"

namespace nbv {

// Where a UAV of `radius` may hover: the Bullet referee for contact, Embree for "inside a solid".
class PoseChecker {
 public:
  PoseChecker(const SceneDescription& scene, const BulletWorld& referee, const EmbreeScene& embree,
              double radius);

  bool overlaps(const Vec3& p) const { return referee_.overlaps(p, radius_); }
  // Most axis rays from p leave through the back of a triangle: p lies inside a closed mesh
  // (meshes wind counter-clockwise seen from outside, as OBJ files do).
  bool insideSolid(const Vec3& p) const;
  bool free(const Vec3& p) const { return !overlaps(p) && !insideSolid(p); }
  double radius() const { return radius_; }

 private:
  const SceneDescription& scene_;
  const BulletWorld& referee_;
  const EmbreeScene& embree_;
  double radius_;
};

struct DatasetView {
  Pose pose;
  bool on_route = false;  // false: a random pose (or a route pose that had to be replaced)
};

struct ViewSamplingOptions {
  int views = 100;
  std::uint64_t seed = 1;
  int route_levels = 3;  // heights of the inspection route
};

// Bounds of the meshes of class "Vessel"; nullopt when the scene has none.
std::optional<Bounds> vesselBounds(const SceneDescription& scene);

// Positions rounded to 1 mm and yaw to 0.01 degree, so a manifest's text is the pose rendered.
Pose quantizePose(const Pose& pose);

// views - views/2 poses on the route (yaw facing the nearest side of the vessel), then views/2
// random poses (uniform in the workspace shrunk by the radius, yaw uniform). Same options, same
// poses. Throws std::runtime_error when the workspace has no free room.
std::vector<DatasetView> sampleDatasetViews(const SceneDescription& scene,
                                            const PoseChecker& checker,
                                            const ViewSamplingOptions& options);

}  // namespace nbv
