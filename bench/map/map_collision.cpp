#include "map/map_collision.h"

#include <algorithm>
#include <cmath>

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
  for (int i = 0; i < pieces; ++i) {
    const Vec3 p0 = a + (b - a) * (double(i) / pieces);
    const Vec3 p1 = a + (b - a) * (double(i + 1) / pieces);
    if (!capsuleFree(p0, p1, reach, options)) return false;
  }
  return true;
}

bool MapCollisionChecker::voxelBlocked(const VoxelKey& key, const CollisionOptions& options) const {
  const VoxelState state = map_.state(key);
  if (state.occupancy == Occupancy::kOccupied) return true;
  if (state.occupancy == Occupancy::kFree || !options.unknown_is_obstacle) return false;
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
      for (long z = kmin[2]; z <= kmax[2]; ++z) {
        key.k[2] = std::uint16_t(z);
        if (squaredDistanceToSegment(coder.centre(key), a, b) > reach2) continue;
        if (voxelBlocked(key, options)) return false;
      }
    }
  }
  return true;
}

}  // namespace nbv
