// Per-ray start values of OctoMap's walk, and the exact rule for "does the walk of this ray visit
// the voxel n planes away", shared by the traversals that decide voxels without walking every ray
// (bundle_traversal.h, projective_traversal.h).
//
// OctoMap's walk (ray_keys.h) from origin o along the float direction d crosses the planes of axis
// i at the times T_i(0) = (border_i - o_i) / d_i, T_i(k+1) = T_i(k) + td_i with td_i = res / |d_i|,
// all in double; each step takes the smallest pending time, ties going to the higher axis. So the
// walk is a merge of three sorted sequences, and the voxel n_i planes away from the origin's voxel
// on each axis (in the ray's step direction) is visited iff every "entry" event (i, T_i(n_i - 1))
// comes before every "exit" event (j, T_j(n_j)), i != j, and its exit time min_j T_j(n_j) is at
// most the ray length (the walk stops once it has walked farther). The last rule replaces
// OctoMap's stop at the end voxel for rays whose end point is more than kFaceMargin from every face
// of its voxel: then the line is deep inside the end voxel at the ray length, so every voxel before
// it exits earlier and every voxel after it later. Rays closer to a face, with a zero direction
// component, or not finite take OctoMap's walk itself ("fragile").
#pragma once

#include <Eigen/Core>
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <span>
#include <vector>

#include "map/voxel_key.h"

namespace nbv {

// End points closer than this to a face of their voxel take OctoMap's own walk: the float direction
// misses the end point by ~1e-6 m at 20 m, so the margin is 100-fold.
constexpr double kFaceMargin = 1e-4;
// The walk's T(k) is a k-fold sum of positive doubles, so it lies within k * 2^-53 (relative) of
// t0 + k td. Bounds scale t0 and td by 1 -/+ 2^-30 first, which covers that and the four roundings
// of evaluating them for every k below 2^22 (a ray in the 16-bit key space crosses fewer than 2^18
// planes), while staying within 2e-8 m of the true time at 20 m: only near-exact ties stay
// undecided.
constexpr double kWiden = 1.0 / double(1 << 30);
constexpr double kShrink = 1.0 - kWiden, kGrow = 1.0 + kWiden;

struct RayTimes {
  double t0[3];  // time of the first plane crossing per axis
  double td[3];  // time between crossings per axis
  double length;
};

// What a traversal that decides voxels without walking every ray did, accumulated over scans.
struct TraversalStats {
  std::size_t rays = 0;          // rays that leave the origin's voxel
  std::size_t fragile = 0;       // of them, walked whole with OctoMap's traversal
  std::size_t exact = 0;         // ties settled with the exact k-fold sum
  double prepare_seconds = 0.0;  // per-ray set-up and sorting
  double walk_seconds = 0.0;     // deciding voxels and walking the fragile rays
};

// The walk's start values of every ray of a scan (rayStart's arithmetic, bit for bit).
struct PreparedRays {
  enum Kind : std::uint8_t {
    kTraced,    // leaves the origin's voxel; decided by the exact rule
    kFragile,   // OctoMap's own walk decides (end near a face, zero component, not finite, ...)
    kInOrigin,  // ends in the origin's voxel: visits nothing
    kNearFace,  // fragile only because its end lies within kFaceMargin of a face (direction,
                // length and octant are set, times are not)
  };
  VoxelKey origin_key;
  double border_lo[3], border_hi[3];            // the origin voxel's walk borders
  std::vector<RayTimes> times;                  // valid for kTraced rays (if asked for)
  std::vector<std::array<float, 3>> direction;  // OctoMap's float direction (kTraced rays)
  std::vector<float> length;                    // OctoMap's float length (kTraced rays)
  std::vector<VoxelKey> end_key;                // KeyCoder::key of the end (finite ends in range)
  std::vector<std::uint8_t> kind;
  std::vector<std::uint8_t> octant;  // bit a set: the ray steps +1 on axis a
};

// Rays are prepared in chunks of this many.
constexpr std::size_t kRayChunk = 256;

// End keys of up to kRayChunk points, bit for bit KeyCoder::key (with inverse = 1 / resolution):
// key[axis][j] = floor(inverse * ends[j][axis]) + kMaxValue; four at a time in float (SSE) where
// that is provably the double result, else KeyCoder's double arithmetic. flags[j]:
// kEndOffKeys when a coordinate is not finite or off the 16-bit key space (KeyCoder::key false),
// kEndNearFace when the point lies within `margin` (in voxels) of a face of its voxel.
constexpr std::uint8_t kEndOffKeys = 1, kEndNearFace = 2;
void endKeys(const Eigen::Vector3f* ends, std::size_t m, double inverse, double margin,
             std::int32_t (&key)[3][kRayChunk], std::uint8_t* flags);

// OctoMap's range test (computeUpdate: (p - origin).norm() <= max_range; the squared norm summed
// in float, its root in double); every point is in range when max_range < 0.
inline bool inRange(const Eigen::Vector3f& p, const Eigen::Vector3f& origin, double max_range) {
  if (max_range < 0.0) return true;
  const float dx = p[0] - origin[0], dy = p[1] - origin[1], dz = p[2] - origin[2];
  return std::sqrt(double(dx * dx + dy * dy + dz * dz)) <= max_range;
}

// inRange for up to kRayChunk points (in[j] = 1 when in range): four at a time in SSE, the root
// taken only for squared norms within a relative 1e-6 of max_range^2, so bit for bit inRange.
void inRangeChunk(const Eigen::Vector3f* ends, std::size_t m, const Eigen::Vector3f& origin,
                  double max_range, std::uint8_t* in);

// Sees each chunk of rays [first, first + count) right after prepareRays has filled their entries,
// on the thread that did (chunks run in parallel), with their float directions dir[axis][j] for
// every ray of the chunk (also rays not kTraced; NaN for zero-length rays): a caller's own per-ray
// pass then runs while the chunk is in cache.
class RayChunkVisitor {
 public:
  virtual ~RayChunkVisitor() = default;
  virtual void chunk(std::size_t first, std::size_t count, const float (&dir)[3][kRayChunk]) = 0;
};

// Fills `rays` for origin -> ends[i], in parallel; `times` false leaves rays.times empty (a caller
// that needs the times of few rays makes them with rayTimes()). False when the origin is outside
// the key space.
bool prepareRays(const KeyCoder& coder, const Eigen::Vector3f& origin,
                 std::span<const Eigen::Vector3f> ends, PreparedRays& rays, bool times = true,
                 RayChunkVisitor* visitor = nullptr);

// The times of ray i from its float direction and length: the same IEEE operations as
// prepareRays (and rayStart), so bit for bit the same values.
inline RayTimes rayTimes(const PreparedRays& rays, const Eigen::Vector3f& origin, double resolution,
                         std::size_t i) {
  RayTimes r;
  for (int k = 0; k < 3; ++k) {
    const float d = rays.direction[i][k];
    r.t0[k] = ((d > 0.0f ? rays.border_hi[k] : rays.border_lo[k]) - double(origin[k])) / double(d);
    r.td[k] = resolution / double(std::fabs(d));
  }
  r.length = double(rays.length[i]);
  return r;
}

constexpr double kInfinity = std::numeric_limits<double>::infinity();

inline double timeAt(double t0, double td, int k) { return t0 + double(k) * td; }

// 1: every ray whose times lie within the bounds visits the state, 0: none does, -1: undecided.
// el/eh: bounds of the entry times (-inf when n_i = 0), xl/xh: of the exit times.
inline int decideBounds(const double el[3], const double eh[3], const double xl[3],
                        const double xh[3], double length_lo, double length_hi) {
  bool all = true;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) {
      if (i == j) continue;
      if (el[i] > xh[j]) return 0;
      if (!(eh[i] < xl[j])) all = false;
    }
  if (std::min(std::min(xl[0], xl[1]), xl[2]) > length_hi) return 0;
  if (all && std::min(std::min(xh[0], xh[1]), xh[2]) <= length_lo) return 1;
  return -1;
}

// The exact rule with the walk's own k-fold sums and its tie order (a tie goes to the higher axis).
inline bool exactVisit(const RayTimes& r, const int n[3]) {
  double entry[3], exit[3];
  for (int a = 0; a < 3; ++a) {
    double t = r.t0[a], previous = -kInfinity;
    for (int k = 0; k < n[a]; ++k) {
      previous = t;
      t += r.td[a];
    }
    entry[a] = previous;
    exit[a] = t;
  }
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) {
      if (i == j) continue;
      if (!(entry[i] < exit[j] || (entry[i] == exit[j] && i > j))) return false;
    }
  return std::min(std::min(exit[0], exit[1]), exit[2]) <= r.length;
}

// Does one ray's walk visit state n (n_i >= 0)? The closed-form bounds settle all but near-exact
// ties; those take the k-fold sums. `exact_ties` counts the latter.
inline bool rayVisits(const RayTimes& r, const int n[3], std::size_t& exact_ties) {
  double el[3], eh[3], xl[3], xh[3];
  for (int a = 0; a < 3; ++a) {
    const double t0l = r.t0[a] * kShrink, tdl = r.td[a] * kShrink;
    const double t0h = r.t0[a] * kGrow, tdh = r.td[a] * kGrow;
    xl[a] = timeAt(t0l, tdl, n[a]);
    xh[a] = timeAt(t0h, tdh, n[a]);
    if (n[a] == 0) {
      el[a] = eh[a] = -kInfinity;
    } else {
      el[a] = timeAt(t0l, tdl, n[a] - 1);
      eh[a] = timeAt(t0h, tdh, n[a] - 1);
    }
  }
  const int d = decideBounds(el, eh, xl, xh, r.length, r.length);
  if (d >= 0) return d == 1;
  ++exact_ties;
  return exactVisit(r, n);
}

}  // namespace nbv
