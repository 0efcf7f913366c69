// The reference gain evaluator, written the way nbvplanner values a view: every voxel whose centre
// lies within range of the viewpoint (and inside the workspace) is tested against each camera's
// field of view; a voxel in some camera's view counts when the straight line from that camera to
// its centre crosses no occupied voxel before it. Slow and simple: the oracle for the panorama
// evaluator's tests and the baseline of its benchmark.
#pragma once

#include <nbv/gain_function.h>
#include <nbv/services.h>

#include <vector>

#include "map/parallel_view_gain.h"
#include "map/semantic_map.h"

namespace nbv {

class ReferenceViewGain : public ParallelViewGain {
 public:
  // `max_range` (metres, 0 = none) caps every camera's range, like MapViewGainOptions::max_range.
  ReferenceViewGain(const SemanticMap& map, const Rig& rig, const GainFunction& gain,
                    const Bounds& workspace, double max_range = 0.0);

  void evaluate(const Vec3& position, std::span<const double> yaws, std::span<double> gains,
                const ViewGainOptions& options) const override;

  // The visible voxels' keys at (position, yaw), in key order.
  void visibleVoxels(const Vec3& position, double yaw, const ViewGainOptions& options,
                     std::vector<VoxelKey>& out) const;

 private:
  double rangeFor(const Camera& camera, const ViewGainOptions& options) const;

  const SemanticMap& map_;
  Rig rig_;
  const GainFunction& gain_;
  Bounds workspace_;
  double max_range_;
};

// Sums the gain function over `keys` (one batch, class distributions read when it needs them).
double sumGain(const SemanticMap& map, const GainFunction& gain, std::span<const VoxelKey> keys);

}  // namespace nbv
