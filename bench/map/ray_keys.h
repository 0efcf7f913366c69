// OctoMap's ray traversal (OcTreeBaseImpl::computeRayKeys, after Amanatides & Woo), written to
// give the same keys as OctoMap 1.9 for the same float origin and end: it keeps OctoMap's mix of
// float (points, direction, length) and double (voxel borders, tMax, tDelta) arithmetic and its
// two stop rules (the end key is reached, or the walked distance passes the ray length).
#pragma once

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>

#include "map/voxel_key.h"

namespace nbv {

// The start of OctoMap's walk from origin to end (OcTreeBaseImpl::computeRayKeys): float direction
// and length, and per axis the step, the time of the first plane crossing and the time between
// crossings. Shared by the per-ray walk and the bundle traversal so both use the same arithmetic.
struct RayStart {
  float direction[3];
  float length;
  int step[3];
  double t_max[3];
  double t_delta[3];
};

inline void rayStart(const KeyCoder& coder, const Eigen::Vector3f& origin,
                     const Eigen::Vector3f& end, const VoxelKey& key_origin, RayStart& r) {
  float* direction = r.direction;
  for (int i = 0; i < 3; ++i) direction[i] = end[i] - origin[i];
  r.length = float(std::sqrt(double(direction[0] * direction[0] + direction[1] * direction[1] +
                                    direction[2] * direction[2])));
  for (int i = 0; i < 3; ++i) direction[i] /= r.length;

  const double resolution = coder.resolution();
  for (int i = 0; i < 3; ++i) {
    r.step[i] = direction[i] > 0.0f ? 1 : (direction[i] < 0.0f ? -1 : 0);
    if (r.step[i] != 0) {
      double border = coder.centre(key_origin.k[i]);
      border += float(r.step[i] * resolution * 0.5);
      r.t_max[i] = (border - double(origin[i])) / double(direction[i]);
      r.t_delta[i] = resolution / double(std::fabs(direction[i]));
    } else {
      r.t_max[i] = std::numeric_limits<double>::max();
      r.t_delta[i] = std::numeric_limits<double>::max();
    }
  }
}

// Calls visit(key) for every voxel from the origin's voxel to the end's, excluding the end voxel,
// in order; visit returns false to stop early. Returns false (visiting nothing) when origin or end
// lies outside the key range.
template <typename Visit>
bool forEachRayKey(const KeyCoder& coder, const Eigen::Vector3f& origin, const Eigen::Vector3f& end,
                   Visit&& visit) {
  VoxelKey key_origin, key_end;
  if (!coder.key(origin.cast<double>(), key_origin) || !coder.key(end.cast<double>(), key_end))
    return false;
  if (key_origin == key_end) return true;
  if (!visit(key_origin)) return true;

  RayStart r;
  rayStart(coder, origin, end, key_origin, r);
  const double length = double(r.length);
  // The crossing times stay in registers and the axis is applied with selects (adding 0.0 leaves
  // a time exactly as it was), so a step is a short dependency chain rather than a hard-to-predict
  // branch: the walk is the fusion's hot loop.
  double t0 = r.t_max[0], t1 = r.t_max[1], t2 = r.t_max[2];
  const double d0 = r.t_delta[0], d1 = r.t_delta[1], d2 = r.t_delta[2];
  int k0 = key_origin.k[0], k1 = key_origin.k[1], k2 = key_origin.k[2];
  const int e0 = key_end.k[0], e1 = key_end.k[1], e2 = key_end.k[2];

  // A ray inside the key space crosses at most 3 * 2^16 voxels; the cap only guards against
  // non-finite input looping forever.
  for (int n = 0; n < 3 * 2 * KeyCoder::kMaxValue; ++n) {
    // OctoMap: x when t0 < t1 and t0 < t2; else y when t1 < t2; else z (ties go to y, then z).
    const bool c01 = t0 < t1, c02 = t0 < t2, c12 = t1 < t2;
    const bool m0 = c01 & c02, m1 = !c01 & c12, m2 = !(m0 | m1);
    k0 += m0 ? r.step[0] : 0;
    k1 += m1 ? r.step[1] : 0;
    k2 += m2 ? r.step[2] : 0;
    t0 += m0 ? d0 : 0.0;
    t1 += m1 ? d1 : 0.0;
    t2 += m2 ? d2 : 0.0;
    if (std::uint16_t(k0) == e0 && std::uint16_t(k1) == e1 && std::uint16_t(k2) == e2) break;
    // Rounding can step past the end voxel without entering it; OctoMap stops once the walked
    // distance exceeds the ray length.
    if (std::min(std::min(t0, t1), t2) > length) break;
    VoxelKey current;
    current.k[0] = std::uint16_t(k0);
    current.k[1] = std::uint16_t(k1);
    current.k[2] = std::uint16_t(k2);
    if (!visit(current)) break;
  }
  return true;
}

}  // namespace nbv
