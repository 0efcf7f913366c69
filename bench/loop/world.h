// The ground-truth world of a run: the scene, its Embree BVH and renderer, the Bullet referee,
// and the surface voxels that coverage is measured against. Only the loop sees it.
#pragma once

#include <memory>

#include "map/voxel_key.h"
#include "render/renderer.h"
#include "scene/bullet_world.h"
#include "scene/embree_scene.h"
#include "scene/scene.h"
#include "scene/surface_voxels.h"

namespace nbv {

class World {
 public:
  World(const std::string& scene_path, double map_resolution);

  const SceneDescription& scene() const { return scene_; }
  const EmbreeScene& embree() const { return *embree_; }
  const Renderer& renderer() const { return *renderer_; }
  const BulletWorld& referee() const { return *bullet_; }
  const SurfaceVoxels& surface() const { return surface_; }
  const KeyCoder& coder() const { return coder_; }

 private:
  SceneDescription scene_;
  KeyCoder coder_;
  std::unique_ptr<EmbreeScene> embree_;
  std::unique_ptr<Renderer> renderer_;
  std::unique_ptr<BulletWorld> bullet_;
  SurfaceVoxels surface_;
};

}  // namespace nbv
