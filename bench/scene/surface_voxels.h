// Ground truth for coverage: the voxels (OctoMap key space) that contain scene surface, per class,
// restricted to the assessment bounds. Exact triangle/box overlap (separating axis test).
#pragma once

#include <vector>

#include "map/voxel_key.h"
#include "scene/scene.h"

namespace nbv {

struct SurfaceVoxels {
  // per_class[c] holds the sorted, unique keys of class c. A voxel touched by two classes is
  // listed under both.
  std::vector<std::vector<VoxelKey>> per_class;
  std::size_t total() const;
};

SurfaceVoxels computeSurfaceVoxels(const SceneDescription& scene, const KeyCoder& coder,
                                   const Bounds& bounds);

}  // namespace nbv
