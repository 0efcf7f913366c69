// Ray walks and frustum tests shared by the gain evaluators (panorama and reference).
#pragma once

#include <nbv/types.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "map/voxel_key.h"

namespace nbv::walk {

inline constexpr double kInf = std::numeric_limits<double>::infinity();

// Where an Amanatides-Woo walk along direction d from o, starting in voxel `key`, crosses its
// first plane per axis (t_max) and how far apart the planes are (t_delta); step is the key step.
struct WalkStart {
  int step[3];
  double t_max[3], t_delta[3];
};

inline WalkStart walkStart(const VoxelKey& key, const Vec3& o, const Vec3& d, double res) {
  WalkStart w;
  for (int i = 0; i < 3; ++i) {
    const double lower = double(int(key.k[i]) - KeyCoder::kMaxValue) * res;
    if (d[i] > 0.0) {
      w.step[i] = 1;
      w.t_max[i] = (lower + res - o[i]) / d[i];
      w.t_delta[i] = res / d[i];
    } else if (d[i] < 0.0) {
      w.step[i] = -1;
      w.t_max[i] = (lower - o[i]) / d[i];
      w.t_delta[i] = -res / d[i];
    } else {
      w.step[i] = 0;
      w.t_max[i] = kInf;
      w.t_delta[i] = kInf;
    }
  }
  return w;
}

// Amanatides-Woo walk over every voxel the segment o + t d, t in [0, length], passes through with
// a positive length, origin voxel first, end voxel included. visit(key) returns false to stop.
// Double precision and an inclusive end, unlike the map's OctoMap-faithful traversal for fusion.
template <typename Visit>
void ray(const KeyCoder& coder, const Vec3& o, const Vec3& d, double length, Visit&& visit) {
  VoxelKey key;
  if (!coder.key(o, key)) return;
  WalkStart w = walkStart(key, o, d, coder.resolution());
  int* step = w.step;
  double* t_max = w.t_max;
  const double* t_delta = w.t_delta;
  while (visit(key)) {
    const int dim =
        t_max[0] < t_max[1] ? (t_max[0] < t_max[2] ? 0 : 2) : (t_max[1] < t_max[2] ? 1 : 2);
    if (!(t_max[dim] < length)) return;
    const int next = int(key.k[dim]) + step[dim];
    if (next < 0 || next >= 2 * KeyCoder::kMaxValue) return;
    key.k[dim] = std::uint16_t(next);
    t_max[dim] += t_delta[dim];
  }
}

// Parameter interval [t0, t1] where the line o + t d lies inside the box; false if it misses.
inline bool clipToBox(const Vec3& o, const Vec3& d, const Vec3& lo, const Vec3& hi, double& t0,
                      double& t1) {
  t0 = -kInf;
  t1 = kInf;
  for (int i = 0; i < 3; ++i) {
    if (d[i] == 0.0) {
      if (o[i] < lo[i] || o[i] > hi[i]) return false;
      continue;
    }
    double a = (lo[i] - o[i]) / d[i];
    double b = (hi[i] - o[i]) / d[i];
    if (a > b) std::swap(a, b);
    t0 = std::max(t0, a);
    t1 = std::min(t1, b);
  }
  return t0 <= t1;
}

// A camera posed in the world, for "is this point in its field of view and range" tests: the
// point must project inside the image (pixel edges [0, width) x [0, height)) in front of the camera
// and lie within `range` (Euclidean, metres) of the camera centre.
struct Frustum {
  Eigen::Matrix3d camera_R_world;
  Vec3 origin;
  double fx, fy, cx, cy, width, height, range2;

  Frustum(const Transform& world_T_camera, const CameraIntrinsics& k, double range)
      : camera_R_world(world_T_camera.linear().transpose()),
        origin(world_T_camera.translation()),
        fx(k.fx),
        fy(k.fy),
        cx(k.cx),
        cy(k.cy),
        width(k.width),
        height(k.height),
        range2(range * range) {}

  bool contains(const Vec3& p) const {
    const Vec3 w = p - origin;
    if (w.squaredNorm() > range2) return false;
    const Vec3 c = camera_R_world * w;
    if (!(c.z() > 0.0)) return false;
    const double u = fx * c.x() / c.z() + cx;
    const double v = fy * c.y() / c.z() + cy;
    return u >= 0.0 && u < width && v >= 0.0 && v < height;
  }
};

}  // namespace nbv::walk
