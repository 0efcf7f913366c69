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
  const float length = r.length;
  const int* step = r.step;
  double* t_max = r.t_max;
  const double* t_delta = r.t_delta;
  VoxelKey current = key_origin;

  // A ray inside the key space crosses at most 3 * 2^16 voxels; the cap only guards against
  // non-finite input looping forever.
  for (int n = 0; n < 3 * 2 * KeyCoder::kMaxValue; ++n) {
    int dim;
    if (t_max[0] < t_max[1])
      dim = t_max[0] < t_max[2] ? 0 : 2;
    else
      dim = t_max[1] < t_max[2] ? 1 : 2;

    current.k[dim] = std::uint16_t(current.k[dim] + step[dim]);
    t_max[dim] += t_delta[dim];
    if (current == key_end) break;
    // Rounding can step past the end voxel without entering it; OctoMap stops once the walked
    // distance exceeds the ray length.
    const double walked = std::min(std::min(t_max[0], t_max[1]), t_max[2]);
    if (walked > double(length)) break;
    if (!visit(current)) break;
  }
  return true;
}

}  // namespace nbv
