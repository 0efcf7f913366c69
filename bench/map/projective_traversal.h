// The union of a scan's OctoMap ray traversals decided voxel by voxel in image space, still exact:
// the marked set equals the union of forEachRayKey() over all rays (tested against it).
//
// Every point of a ray from the origin projects to the same image point, so a ray can visit a
// voxel only if its direction projects inside the voxel's projection (a central projection from
// the scan's origin; any orientation and focal length keep this true, a camera-aligned one only
// makes it fast). The rays are sorted into the cells of that image, and a min/max pyramid of their
// lengths per cell answers, for a box of voxels, "no ray in its footprint gets as far as the box"
// (skip it) or "every cell of its footprint holds rays that pass all of it, and every voxel of it
// covers a whole cell" (mark it all). The rest is split 8 -> 4 -> 2 -> 1, and single voxels take
// the exact visit rule of ray_times.h (OctoMap's arithmetic) against the rays of their footprint
// until one visits. Margins of 1e-6 (relative) on distances and 1e-3 pixel on footprints cover
// the float direction and the double arithmetic; they only make a box undecided, never wrong.
// Rays whose end lies near a voxel face are decided this way up to two voxel diagonals before
// their end and walked from there with OctoMap's loop (bit-exact crossing times); other fragile
// rays (ray_times.h) and rays outside the image take OctoMap's whole walk. Boxes run in parallel
// and each writes only its own block's marks, so the result does not depend on the thread count.
//
// Cost: the pyramid decides the free space in front of surfaces by the block and the space behind
// them by the block, so the exact rule runs only on voxels near surfaces and silhouettes.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <span>
#include <vector>

#include "map/ray_marks.h"
#include "map/ray_times.h"
#include "map/voxel_key.h"

namespace nbv {

// The image the rays are sorted into: pixel (u, v) of direction d is
// (fx c_x / c_z + cx, fy c_y / c_z + cy) with c = camera_R_world d. Pass the camera's own (the
// scan's rays then fall one per pixel); without one a view along the rays' mean direction is made.
struct ScanProjection {
  Eigen::Matrix3d camera_R_world = Eigen::Matrix3d::Identity();
  double fx = 256.0, fy = 256.0, cx = 256.0, cy = 144.0;
  int width = 512, height = 288;
};

struct ProjectiveStats : TraversalStats {
  std::size_t boxes = 0;        // boxes (8^3 down to single voxels) tested against the pyramid
  std::size_t voxel_tests = 0;  // single voxels that took the exact rule
  std::size_t ray_tests = 0;    // ray-voxel decisions of the exact rule
};

// Per-map scratch kept between scans.
struct ProjectiveScratch {
  PreparedRays prepared;
  std::vector<std::uint32_t> cell_of;     // per input ray; kNoCell when not in the image
  std::vector<std::uint32_t> cell_start;  // CSR: rays of cell c = sorted[cell_start[c] ..]
  std::vector<std::uint32_t> fill;        // write cursors of the sort
  std::vector<std::uint32_t> sorted;      // traced rays (input index) in cell order
  std::vector<std::uint32_t> fragile;
  struct Tail {
    std::uint32_t ray;
    float length;  // its true length (the cells see a shorter one)
  };
  std::vector<Tail> tails;         // near-face rays: cells up to a point, then walkTail
  std::vector<float> true_length;  // per ray; set for near-face rays with a cell
  MarkGrid hits;                   // the hit_keys inside the grid
  // Pyramid of per-cell length bounds, level 0 = cells; an empty cell has min 0 and max 0.
  struct Level {
    int width = 0, height = 0;
    std::vector<float> lo, hi;
  };
  std::vector<Level> levels;
  ProjectiveStats stats;
};

// Resets `grid` around `origin` for rays of length up to `reach` (MarkGrid::reset) and marks the
// union of the voxels OctoMap's traversal crosses on each ray origin -> ends[i] (end voxels
// excluded). `projection` may be null. `hit_keys`: voxels that get the occupied update in this
// scan (the end voxels of every return in range, also of rays not in `ends`); they are left
// unmarked where deciding them would cost (the map skips their free update anyway). Returns false
// when the grid would leave the key space, a ray leaves it, or the origin lies within a
// micrometre of a voxel face; the caller then takes another path.
bool markRaysProjective(const KeyCoder& coder, const Eigen::Vector3f& origin,
                        std::span<const Eigen::Vector3f> ends,
                        std::span<const VoxelKey> hit_keys, const ScanProjection* projection,
                        double reach, MarkGrid& grid, ProjectiveScratch& scratch);

}  // namespace nbv
