#include "map/ray_marks.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>

#include "map/ray_keys.h"

namespace nbv {

bool MarkGrid::reset(const KeyCoder& coder, const Eigen::Vector3f& origin, double reach) {
  VoxelKey centre;
  if (!(reach >= 0.0) || !std::isfinite(reach) || !coder.key(origin.cast<double>(), centre))
    return false;
  const int half = int(std::ceil(reach / coder.resolution())) + 2;
  int count = 0;
  for (int a = 0; a < 3; ++a) {
    const int first = (int(centre.k[a]) - half) & ~(kBlockSide - 1);
    const int last = (int(centre.k[a]) + half) | (kBlockSide - 1);
    if (first < 0 || last >= 2 * KeyCoder::kMaxValue) return false;
    lo[a] = first;
    count = std::max(count, (last - first + 1) / kBlockSide);
  }
  blocks = count;
  words.assign(std::size_t(count) * count * count * kWordsPerBlock, 0);
  return true;
}

bool markWalk(const KeyCoder& coder, const Eigen::Vector3f& origin, const Eigen::Vector3f& end,
              MarkGrid& grid) {
  bool inside = true;
  forEachRayKey(coder, origin, end, [&](const VoxelKey& k) {
    if (!grid.contains(k)) return inside = false;
    grid.mark(k);
    return true;
  });
  return inside;
}

bool markWalks(const KeyCoder& coder, const Eigen::Vector3f& origin,
               std::span<const Eigen::Vector3f> ends, std::span<const std::uint32_t> which,
               MarkGrid& grid) {
  std::atomic<bool> failed{false};
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, which.size(), 64),
                    [&](const tbb::blocked_range<std::size_t>& r) {
                      for (std::size_t i = r.begin(); i < r.end(); ++i)
                        if (!markWalk(coder, origin, ends[which[i]], grid))
                          failed.store(true, std::memory_order_relaxed);
                    });
  return !failed.load();
}

bool markRays(const KeyCoder& coder, const Eigen::Vector3f& origin,
              std::span<const Eigen::Vector3f> ends, double reach, MarkGrid& grid) {
  if (!grid.reset(coder, origin, reach)) return false;
  std::atomic<bool> failed{false};
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, ends.size(), 1024),
                    [&](const tbb::blocked_range<std::size_t>& r) {
                      for (std::size_t i = r.begin(); i < r.end(); ++i)
                        if (!markWalk(coder, origin, ends[i], grid))
                          failed.store(true, std::memory_order_relaxed);
                    });
  return !failed.load();
}

}  // namespace nbv
