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

namespace {

// One ray's OctoMap walk (ray_keys.h: same start values, same comparisons, same stop rules, so the
// same voxels) with the hot loop made branch-light: the axis choice is a conditional move, the
// key is three 21-bit fields of one integer (one compare for "end voxel reached"), and the loop
// needs no bounds test: a walk takes at most |dk| steps (the key difference summed over the axes)
// plus the few rounding may add past the end, and the grid reaches two voxels past every end.
// Returns false when the walk did not end where it must (then the caller falls back).
bool walkIntoGrid(const KeyCoder& coder, const Eigen::Vector3f& origin, const VoxelKey& key_origin,
                  const Eigen::Vector3f& end, MarkGrid& grid) {
  VoxelKey key_end;
  if (!coder.key(end.cast<double>(), key_end)) return true;  // OctoMap skips such rays too
  if (key_origin == key_end) return true;
  if (!grid.contains(key_end)) return false;
  constexpr int kShift = 21;
  constexpr std::uint64_t kField = (std::uint64_t(1) << kShift) - 1;
  auto pack = [&](const VoxelKey& k) {
    return std::uint64_t(k.k[0] - grid.lo[0]) |
           (std::uint64_t(k.k[1] - grid.lo[1]) << kShift) |
           (std::uint64_t(k.k[2] - grid.lo[2]) << (2 * kShift));
  };
  const std::size_t b = std::size_t(grid.blocks);
  std::uint64_t* words = grid.words.data();
  auto mark = [&](std::uint64_t p) {
    const unsigned x = unsigned(p & kField), y = unsigned((p >> kShift) & kField),
                   z = unsigned(p >> (2 * kShift));
    const std::size_t block = (x >> kBlockShift) + b * ((y >> kBlockShift) + b * (z >> kBlockShift));
    std::atomic_ref<std::uint64_t> w(words[block * MarkGrid::kWordsPerBlock + (z & (kBlockSide - 1))]);
    const std::uint64_t bit = std::uint64_t(1) << ((x & (kBlockSide - 1)) |
                                                   ((y & (kBlockSide - 1)) << kBlockShift));
    if (!(w.load(std::memory_order_relaxed) & bit)) w.fetch_or(bit, std::memory_order_relaxed);
  };

  const unsigned side = unsigned(grid.side());
  auto inside = [&](std::uint64_t q) {
    return unsigned(q & kField) < side && unsigned((q >> kShift) & kField) < side &&
           unsigned(q >> (2 * kShift)) < side;
  };
  std::uint64_t p = pack(key_origin);
  const std::uint64_t p_end = pack(key_end);
  mark(p);
  RayStart r;
  rayStart(coder, origin, end, key_origin, r);
  std::int64_t inc[3];
  int budget = 3;  // steps rounding may add past the end voxel
  for (int a = 0; a < 3; ++a) {
    inc[a] = std::int64_t(r.step[a]) * (std::int64_t(1) << (kShift * a));
    budget += std::abs(int(key_end.k[a]) - int(key_origin.k[a]));
  }
  // The three crossing times stay in registers and the chosen axis is applied with selects (adding
  // 0.0 leaves a time unchanged, exactly), so a step is a short dependency chain, not a branch.
  double t0 = r.t_max[0], t1 = r.t_max[1], t2 = r.t_max[2];
  const double d0 = r.t_delta[0], d1 = r.t_delta[1], d2 = r.t_delta[2];
  const double length = double(r.length);
  for (; budget > 0; --budget) {
    // OctoMap: x when t0 < t1 and t0 < t2; else y when t1 < t2; else z (ties go to y, then z).
    // The three compares are independent, so they do not lengthen the chain.
    const bool c01 = t0 < t1, c02 = t0 < t2, c12 = t1 < t2;
    const bool m0 = c01 & c02, m1 = !c01 & c12, m2 = !(m0 | m1);
    p += std::uint64_t(inc[0] & -std::int64_t(m0)) + std::uint64_t(inc[1] & -std::int64_t(m1)) +
         std::uint64_t(inc[2] & -std::int64_t(m2));
    t0 += m0 ? d0 : 0.0;
    t1 += m1 ? d1 : 0.0;
    t2 += m2 ? d2 : 0.0;
    if (p == p_end) return true;
    if (std::min(std::min(t0, t1), t2) > length) return true;
    if (budget <= 3 && !inside(p)) return false;  // past the end voxel: rare, keep to the grid
    mark(p);
  }
  return false;
}

}  // namespace

bool markRays(const KeyCoder& coder, const Eigen::Vector3f& origin,
              std::span<const Eigen::Vector3f> ends, double reach, MarkGrid& grid) {
  if (!grid.reset(coder, origin, reach)) return false;
  VoxelKey key_origin;
  if (!coder.key(origin.cast<double>(), key_origin)) return false;
  std::atomic<bool> failed{false};
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, ends.size(), 1024),
                    [&](const tbb::blocked_range<std::size_t>& r) {
                      for (std::size_t i = r.begin(); i < r.end(); ++i)
                        if (!walkIntoGrid(coder, origin, key_origin, ends[i], grid))
                          failed.store(true, std::memory_order_relaxed);
                    });
  return !failed.load();
}

}  // namespace nbv
