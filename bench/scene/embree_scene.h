// The scene as an Embree BVH: one triangle geometry per mesh, geometry id → class.
#pragma once

#include <embree3/rtcore.h>

#include <vector>

#include "scene/scene.h"

namespace nbv {

class EmbreeScene {
 public:
  explicit EmbreeScene(const SceneDescription& scene);
  ~EmbreeScene();
  EmbreeScene(const EmbreeScene&) = delete;
  EmbreeScene& operator=(const EmbreeScene&) = delete;

  RTCScene handle() const { return scene_; }
  RTCDevice device() const { return device_; }
  // Class of the mesh behind an Embree geometry id.
  int classOf(unsigned geom_id) const { return geom_class_[geom_id]; }
  // Mesh index (into SceneDescription::meshes) behind an Embree geometry id.
  int meshOf(unsigned geom_id) const { return geom_mesh_[geom_id]; }

 private:
  RTCDevice device_ = nullptr;
  RTCScene scene_ = nullptr;
  std::vector<int> geom_class_;
  std::vector<int> geom_mesh_;
};

}  // namespace nbv
