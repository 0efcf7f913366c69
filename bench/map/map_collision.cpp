#include "map/map_collision.h"

#include <algorithm>
#include <cmath>
#include <cstdint>

#include "map/voxel_blocks.h"

namespace nbv {
namespace {

double squaredDistanceToSegment(const Vec3& p, const Vec3& a, const Vec3& b) {
  const Vec3 ab = b - a;
  const double len2 = ab.squaredNorm();
  const double t = len2 > 0.0 ? std::clamp((p - a).dot(ab) / len2, 0.0, 1.0) : 0.0;
  return (a + t * ab - p).squaredNorm();
}

}  // namespace

MapCollisionChecker::MapCollisionChecker(const SemanticMap& map) : map_(map) {}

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
  VoxelKey key;
  for (long x = kmin[0]; x <= kmax[0]; ++x) {
    key.k[0] = std::uint16_t(x);
    for (long y = kmin[1]; y <= kmax[1]; ++y) {
      key.k[1] = std::uint16_t(y);
      for (long z = kmin[2]; z <= kmax[2];) {
        // One map block's run of this column at a time: one block look-up for the run.
        const long run_end = std::min(kmax[2], z | long(kBlockSide - 1));
        key.k[2] = std::uint16_t(z);
        const SemanticMap::BlockView block = map_.blockView(key);
        for (; z <= run_end; ++z) {
          key.k[2] = std::uint16_t(z);
          if (squaredDistanceToSegment(coder.centre(key), a, b) > reach2) continue;
          if (voxelBlocked(key, block.occupancy(key), options)) return false;
        }
      }
    }
  }
  return true;
}

}  // namespace nbv
