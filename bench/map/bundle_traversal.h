// The union of a scan's OctoMap ray traversals, computed per bundle of rays with nearly the same
// direction instead of one walk per ray, and still exact: the marked set equals the union of
// forEachRayKey() over all rays, voxel for voxel (tested against it on rendered and adversarial
// scans).
//
// Why it is exact: each decision uses the visit rule of ray_times.h (OctoMap's own arithmetic);
// fragile rays take OctoMap's walk.
//
// Why it is fast. T_i(k) only grows when |d_i| shrinks (IEEE rounding is monotone), so for a
// bundle the smallest and largest |d_i| bound every member's times; with closed-form bounds of the
// k-fold sum (t0 + k td, widened by its worst-case rounding) a bundle decides "all members visit
// this voxel" or "none does" in a few multiplies. A bundle walks its voxels breadth first from the
// origin's voxel, one test per candidate (the next voxel on each axis); undecided voxels go to the
// halves of the bundle, down to single rays, and only a tie closer than the rounding bound is
// settled by the exact k-fold sum. Bundles are rays sorted into direction tiles (octant and
// gnomonic coordinates), so a bundle's voxels form a thin tube and the scan costs about the sum
// of the tubes, not the sum of the rays' lengths (the rays of one camera overlap ~400-fold in the
// shipyard's scans). Bundles run in parallel; marks are idempotent, so the result does not depend
// on the thread count.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <span>
#include <vector>

#include "map/ray_marks.h"
#include "map/ray_times.h"
#include "map/voxel_key.h"

namespace nbv {

struct BundleStats : TraversalStats {
  std::size_t bundles = 0;
  std::size_t tests = 0;  // bundle and ray decisions
};

// Per-map scratch kept between scans, so a scan allocates nothing once warmed up.
struct BundleScratch {
  PreparedRays prepared;              // per input ray
  std::vector<const RayTimes*> rays;  // the bundled ones, sorted by tile
  std::vector<std::uint32_t> tile;    // per input ray; kNoTile when not bundled
  std::vector<std::uint32_t> tile_start;
  std::vector<std::uint32_t> fragile;
  std::vector<std::uint32_t> bundle_start;  // bundle b = rays[bundle_start[b], bundle_start[b+1])
  std::vector<std::uint8_t> bundle_octant;
  BundleStats stats;
};

// Resets `grid` around `origin` for rays of length up to `reach` (MarkGrid::reset) and marks the
// union of the voxels OctoMap's traversal crosses on each ray origin -> ends[i] (end voxels
// excluded). Returns false when the grid would leave the key space or a ray leaves it; the caller
// then uses the serial path.
bool markRayBundles(const KeyCoder& coder, const Eigen::Vector3f& origin,
                    std::span<const Eigen::Vector3f> ends, double reach, MarkGrid& grid,
                    BundleScratch& scratch);

}  // namespace nbv
