// The voxels a scan's rays cross, marked in a dense byte grid around the sensor, with rays
// traversed in parallel. Marking is idempotent, so the marked set is the union of the rays' voxel
// sets whatever the thread count or the order the rays are taken in: the fast fusion path gives
// the identical map to the serial one (same keys, same single update per voxel and scan).
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <span>
#include <vector>

#include "map/voxel_key.h"

namespace nbv {

// A dense box of voxel keys: lo .. lo + side - 1 on each axis, x fastest.
struct MarkGrid {
  int lo[3] = {0, 0, 0};
  int side = 0;
  std::vector<std::uint8_t> marks;

  std::size_t index(const VoxelKey& key) const {
    return std::size_t(key.k[0] - lo[0]) +
           std::size_t(side) *
               (std::size_t(key.k[1] - lo[1]) + std::size_t(side) * std::size_t(key.k[2] - lo[2]));
  }
};

// Sizes `grid` to hold every voxel within `reach` metres of `origin` (block aligned, so the
// merge can visit it block by block), clears it, and marks the voxels each ray origin -> ends[i]
// crosses (OctoMap's traversal, end voxel excluded). Returns false when the box would leave the
// key space or a ray leaves the box (then the marks are incomplete); the caller then uses the
// serial path.
bool markRays(const KeyCoder& coder, const Eigen::Vector3f& origin,
              std::span<const Eigen::Vector3f> ends, double reach, MarkGrid& grid);

}  // namespace nbv
