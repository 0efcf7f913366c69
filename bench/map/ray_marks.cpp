#include "map/ray_marks.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <atomic>
#include <cmath>

#include "map/ray_keys.h"
#include "map/voxel_blocks.h"

namespace nbv {

bool markRays(const KeyCoder& coder, const Eigen::Vector3f& origin,
              std::span<const Eigen::Vector3f> ends, double reach, MarkGrid& grid) {
  VoxelKey centre;
  if (!(reach >= 0.0) || !std::isfinite(reach) || !coder.key(origin.cast<double>(), centre))
    return false;
  // Two voxels of slack: the traversal's float arithmetic may stray one voxel past the ray.
  const int half = int(std::ceil(reach / coder.resolution())) + 2;
  int side = 0;
  for (int a = 0; a < 3; ++a) {
    const int lo = (int(centre.k[a]) - half) & ~(kBlockSide - 1);
    const int hi = ((int(centre.k[a]) + half) | (kBlockSide - 1));
    if (lo < 0 || hi >= 2 * KeyCoder::kMaxValue) return false;
    grid.lo[a] = lo;
    side = std::max(side, hi - lo + 1);
  }
  grid.side = side;
  grid.marks.assign(std::size_t(side) * side * side, 0);

  std::uint8_t* marks = grid.marks.data();
  const int lo0 = grid.lo[0], lo1 = grid.lo[1], lo2 = grid.lo[2];
  const std::size_t s = std::size_t(side);
  std::atomic<bool> outside{false};
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, ends.size(), 1024),
                    [&](const tbb::blocked_range<std::size_t>& r) {
                      auto mark = [&](const VoxelKey& k) {
                        const int x = k.k[0] - lo0, y = k.k[1] - lo1, z = k.k[2] - lo2;
                        if (unsigned(x) >= s || unsigned(y) >= s || unsigned(z) >= s) {
                          outside.store(true, std::memory_order_relaxed);
                          return false;
                        }
                        std::atomic_ref<std::uint8_t>(marks[std::size_t(x) + s * (y + s * z)])
                            .store(1, std::memory_order_relaxed);
                        return true;
                      };
                      for (std::size_t i = r.begin(); i < r.end(); ++i)
                        forEachRayKey(coder, origin, ends[i], mark);
                    });
  return !outside.load();
}

}  // namespace nbv
