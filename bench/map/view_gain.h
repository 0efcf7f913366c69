// The gain of a viewpoint on the semantic map: the voxels the rig would see from a pose, found by
// casting rays through a subsampled pixel grid of every camera, each stopping at the first
// occupied voxel, deduplicated, then valued in one batch by the configured gain function and
// summed (eq. 12 for Bircher's gain, 17 and 18 for the paper's).
//
// This is the straightforward evaluator: one pass per yaw, no caching. The interface already takes
// a set of yaws so a faster evaluator (shared rays for a quantized yaw set, per-voxel gain cached
// by map revision) can replace it behind nbv::ViewGain without touching the planners.
#pragma once

#include <nbv/gain_function.h>
#include <nbv/services.h>
#include <nbv/types.h>

#include <cstddef>
#include <span>
#include <vector>

#include "map/parallel_view_gain.h"
#include "map/semantic_map.h"

namespace nbv {

struct MapViewGainOptions {
  // One ray per ray_stride x ray_stride pixel block, through the centre pixel of the block. Keep
  // it below fx * resolution / range so that voxels at the far end of the range are still crossed
  // by at least one ray (0.4 m voxels at 8 m are 12.8 pixels wide for fx = 256).
  int ray_stride = 8;
  // Metres; rays end at min(camera max_range, this, the evaluate() call's max_range). 0 = no cap.
  double max_range = 0.0;
};

class MapViewGain : public ParallelViewGain {
 public:
  // The map, rig and gain function must outlive this object. `workspace` bounds the voxels that
  // count: a voxel whose centre lies outside it is traversed (it can still occlude) but not valued.
  MapViewGain(const SemanticMap& map, const Rig& rig, const GainFunction& gain,
              const Bounds& workspace, const MapViewGainOptions& options = {});

  // gains[i] = sum of the gain function over the distinct voxels visible at (position, yaws[i]).
  // Ranges are Euclidean along each ray; the camera's min_range is ignored because the map fills
  // the space in front of the sensor from its origin. Thread-safe and deterministic.
  void evaluate(const Vec3& position, std::span<const double> yaws, std::span<double> gains,
                const ViewGainOptions& options) const override;

  // The distinct voxels inside the workspace that the rig sees at (position, yaw), in the order
  // rays first reach them (cameras in rig order, pixel rows top to bottom).
  void visibleVoxels(const Vec3& position, double yaw, const ViewGainOptions& options,
                     std::vector<VoxelKey>& out) const;

  // Rays cast per yaw, over all cameras.
  std::size_t rayCount() const;

 private:
  struct CameraRays {
    Transform body_T_camera;
    std::vector<Vec3> directions;  // unit vectors in the camera frame
    double max_range = 0.0;
  };
  struct Scratch;

  void collect(const Vec3& position, double yaw, const ViewGainOptions& options,
               Scratch& scratch) const;
  double rangeFor(const CameraRays& camera, const ViewGainOptions& options) const;

  const SemanticMap& map_;
  const GainFunction& gain_;
  Bounds workspace_;
  MapViewGainOptions options_;
  std::vector<CameraRays> cameras_;
};

}  // namespace nbv
