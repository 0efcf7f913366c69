// OctoMap's ray traversal (OcTreeBaseImpl::computeRayKeys, after Amanatides & Woo), written to
// give the same keys as OctoMap 1.9 for the same float origin and end: it keeps OctoMap's mix of
// float (points, direction, length) and double (voxel borders, tMax, tDelta) arithmetic and its
// two stop rules (the end key is reached, or the walked distance passes the ray length).
#pragma once

#include <Eigen/Core>
#include <cmath>
#include <cstdint>
#include <limits>

#include "map/voxel_key.h"

namespace nbv {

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

  float direction[3] = {end[0] - origin[0], end[1] - origin[1], end[2] - origin[2]};
  const float length = float(std::sqrt(double(
      direction[0] * direction[0] + direction[1] * direction[1] + direction[2] * direction[2])));
  for (float& d : direction) d /= length;

  const double resolution = coder.resolution();
  int step[3];
  double t_max[3];
  double t_delta[3];
  VoxelKey current = key_origin;
  for (int i = 0; i < 3; ++i) {
    step[i] = direction[i] > 0.0f ? 1 : (direction[i] < 0.0f ? -1 : 0);
    if (step[i] != 0) {
      double border = coder.centre(current.k[i]);
      border += float(step[i] * resolution * 0.5);
      t_max[i] = (border - double(origin[i])) / double(direction[i]);
      t_delta[i] = resolution / double(std::fabs(direction[i]));
    } else {
      t_max[i] = std::numeric_limits<double>::max();
      t_delta[i] = std::numeric_limits<double>::max();
    }
  }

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
