#include "map/map_collision.h"

#include <algorithm>
#include <array>
#include <atomic>
#include <cmath>
#include <cstdint>
#include <vector>

namespace nbv {
namespace {

double squaredDistanceToSegment(const Vec3& p, const Vec3& a, const Vec3& b) {
  const Vec3 ab = b - a;
  const double len2 = ab.squaredNorm();
  const double t = len2 > 0.0 ? std::clamp((p - a).dot(ab) / len2, 0.0, 1.0) : 0.0;
  return (a + t * ab - p).squaredNorm();
}

// Occupancy of 8^3 voxels (keys from multiples of 8), read from the map once per map revision:
// the edges of one planning step cross the same voxels many times, and one brick look-up replaces
// one map look-up per voxel.
constexpr int kBrickShift = 3;
constexpr int kBrickSide = 1 << kBrickShift;

struct StateBrick {
  std::array<Occupancy, kBrickSide * kBrickSide * kBrickSide> occupancy;
};

// Per thread: the bricks one checker has read at one map revision, by brick code (open addressing).
struct StateCache {
  static constexpr std::uint64_t kEmpty = ~std::uint64_t(0);
  static constexpr std::size_t kMaxBricks = 1u << 14;  // then it starts afresh (~8 MB)
  std::uint64_t owner = 0;
  std::uint64_t revision = ~std::uint64_t(0);
  std::vector<std::uint64_t> codes;
  std::vector<std::uint32_t> slots;
  std::vector<StateBrick> bricks;

  void reset(std::uint64_t new_owner, std::uint64_t new_revision) {
    owner = new_owner;
    revision = new_revision;
    codes.assign(1u << 12, kEmpty);
    slots.assign(codes.size(), 0);
    bricks.clear();
  }
  // The brick of key (x, y, z) (any voxel of it), read from the map when new.
  const StateBrick& brick(const SemanticMap& map, std::uint64_t x, std::uint64_t y,
                          std::uint64_t z) {
    const std::uint64_t bx = x >> kBrickShift, by = y >> kBrickShift, bz = z >> kBrickShift;
    const std::uint64_t code = (bx << 26) | (by << 13) | bz;
    std::size_t mask = codes.size() - 1;
    std::size_t i = std::size_t((code * 0x9E3779B97F4A7C15ull) >> 40) & mask;
    while (codes[i] != kEmpty) {
      if (codes[i] == code) return bricks[slots[i]];
      i = (i + 1) & mask;
    }
    if (2 * (bricks.size() + 1) > codes.size()) {
      grow();
      return brick(map, x, y, z);
    }
    StateBrick b;
    for (int v = 0; v < kBrickSide * kBrickSide * kBrickSide; ++v) {
      const VoxelKey k{{std::uint16_t((bx << kBrickShift) + std::uint64_t(v & 7)),
                        std::uint16_t((by << kBrickShift) + std::uint64_t((v >> 3) & 7)),
                        std::uint16_t((bz << kBrickShift) + std::uint64_t(v >> 6))}};
      b.occupancy[std::size_t(v)] = map.state(k).occupancy;
    }
    codes[i] = code;
    slots[i] = std::uint32_t(bricks.size());
    bricks.push_back(b);
    return bricks.back();
  }

 private:
  void grow() {
    std::vector<std::uint64_t> old = std::move(codes);
    std::vector<std::uint32_t> old_slots = std::move(slots);
    codes.assign(old.size() * 2, kEmpty);
    slots.assign(codes.size(), 0);
    const std::size_t mask = codes.size() - 1;
    for (std::size_t j = 0; j < old.size(); ++j) {
      if (old[j] == kEmpty) continue;
      std::size_t i = std::size_t((old[j] * 0x9E3779B97F4A7C15ull) >> 40) & mask;
      while (codes[i] != kEmpty) i = (i + 1) & mask;
      codes[i] = old[j];
      slots[i] = old_slots[j];
    }
  }
};

StateCache& stateCache(std::uint64_t owner, const SemanticMap& map) {
  thread_local StateCache cache;
  if (cache.owner != owner || cache.revision != map.revision() ||
      cache.bricks.size() >= StateCache::kMaxBricks)
    cache.reset(owner, map.revision());
  return cache;
}

}  // namespace

MapCollisionChecker::MapCollisionChecker(const SemanticMap& map) : map_(map) {
  static std::atomic<std::uint64_t> next_id{1};
  id_ = next_id++;
}

double MapCollisionChecker::margin() const {
  return 0.5 * std::sqrt(3.0) * map_.coder().resolution();
}

bool MapCollisionChecker::pointFree(const Vec3& p, const CollisionOptions& options) const {
  return capsuleFree(p, p, options.radius + margin(), options);
}

bool MapCollisionChecker::segmentFree(const Vec3& a, const Vec3& b,
                                      const CollisionOptions& options) const {
  const double reach = options.radius + margin();
  // Long segments are cut into pieces so each piece's bounding box stays close to its capsule;
  // the union of the pieces' capsules is the segment's capsule, so nothing is skipped.
  const double piece = std::max(reach, map_.coder().resolution());
  const double length = (b - a).norm();
  const int pieces = std::max(1, int(std::ceil(length / piece)));
  // Last piece first: a planner's edge starts at a tree node, in known free space, and when it is
  // blocked it mostly is toward its far end; the answer is the same in any order.
  for (int i = pieces - 1; i >= 0; --i) {
    const Vec3 p0 = a + (b - a) * (double(i) / pieces);
    const Vec3 p1 = a + (b - a) * (double(i + 1) / pieces);
    if (!capsuleFree(p0, p1, reach, options)) return false;
  }
  return true;
}

bool MapCollisionChecker::voxelBlocked(const VoxelKey& key, Occupancy occupancy,
                                       const CollisionOptions& options) const {
  if (occupancy == Occupancy::kOccupied) return true;
  if (occupancy == Occupancy::kFree || !options.unknown_is_obstacle) return false;
  if (options.bubble_radius > 0.0) {
    const Vec3 c = map_.coder().centre(key);
    if ((c - options.bubble_centre).squaredNorm() <= options.bubble_radius * options.bubble_radius)
      return false;
  }
  return true;
}

bool MapCollisionChecker::capsuleFree(const Vec3& a, const Vec3& b, double reach,
                                      const CollisionOptions& options) const {
  if (!a.allFinite() || !b.allFinite() || !std::isfinite(reach)) return false;
  const KeyCoder& coder = map_.coder();
  const double res = coder.resolution();
  const Vec3 lo = a.cwiseMin(b).array() - reach;
  const Vec3 hi = a.cwiseMax(b).array() + reach;
  // Keys whose voxel centres, (k - kMaxValue + 0.5) * res, fall inside [lo, hi] on each axis.
  long kmin[3], kmax[3];
  for (int i = 0; i < 3; ++i) {
    kmin[i] = long(std::ceil(lo[i] / res - 0.5)) + KeyCoder::kMaxValue;
    kmax[i] = long(std::floor(hi[i] / res - 0.5)) + KeyCoder::kMaxValue;
    // The sphere reaches past the map's key space: space the map cannot describe is not free.
    if (kmin[i] < 0 || kmax[i] >= 2L * KeyCoder::kMaxValue) return false;
  }
  const double reach2 = reach * reach;
  StateCache& cache = stateCache(id_, map_);
  VoxelKey key;
  for (long x = kmin[0]; x <= kmax[0]; ++x) {
    key.k[0] = std::uint16_t(x);
    for (long y = kmin[1]; y <= kmax[1]; ++y) {
      key.k[1] = std::uint16_t(y);
      for (long z = kmin[2]; z <= kmax[2];) {
        // One brick's run of this column at a time.
        const long run_end = std::min(kmax[2], z | long(kBrickSide - 1));
        const StateBrick& brick =
            cache.brick(map_, std::uint64_t(x), std::uint64_t(y), std::uint64_t(z));
        const std::size_t xy = std::size_t((x & 7) | ((y & 7) << kBrickShift));
        for (; z <= run_end; ++z) {
          key.k[2] = std::uint16_t(z);
          if (squaredDistanceToSegment(coder.centre(key), a, b) > reach2) continue;
          const Occupancy occupancy = brick.occupancy[xy | std::size_t((z & 7) << 6)];
          if (voxelBlocked(key, occupancy, options)) return false;
        }
      }
    }
  }
  return true;
}

}  // namespace nbv
