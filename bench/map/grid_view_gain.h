// The fast gain evaluator: every yaw of a set in one pass over the voxels around a position.
// Visibility is the reference's (a voxel counts when the line to its centre crosses no occupied
// voxel) but computed by dynamic programming instead of one ray per voxel: a voxel is visible
// when the neighbour the line enters it from is visible and not occupied, so each voxel's
// visibility costs one step however far it is. The rig turns about the vertical axis only, so
// visibility is shared by all yaws; per yaw a voxel counts when its centre lies in some camera's
// field of view and range (the reference's frustum test). States and per-voxel gains are cached
// while the map revision stays the same: the nodes of one planning step share most voxels.
//
// Approximations: lines start at the body position rather than at each camera (the rig's cameras
// sit centimetres from it), and a line's path is re-aimed at the centre of each voxel it enters.
#pragma once

#include <nbv/gain_function.h>
#include <nbv/services.h>

#include <cstdint>
#include <span>
#include <vector>

#include "map/semantic_map.h"

namespace nbv {

class GridViewGain : public ViewGain {
 public:
  // `max_range` (metres, 0 = none) caps every camera's range.
  GridViewGain(const SemanticMap& map, const Rig& rig, const GainFunction& gain,
               const Bounds& workspace, double max_range = 0.0);

  void evaluate(const Vec3& position, std::span<const double> yaws, std::span<double> gains,
                const ViewGainOptions& options) const override;

  // The visible voxels' keys at (position, yaw), in key order.
  void visibleVoxels(const Vec3& position, double yaw, const ViewGainOptions& options,
                     std::vector<VoxelKey>& out) const;

 private:
  struct Scratch;
  // Fills scratch with the voxels in view for some yaw and a bit mask of the yaws that see each.
  void collect(const Vec3& position, std::span<const double> yaws, const ViewGainOptions& options,
               Scratch& scratch) const;
  double rangeFor(const Camera& camera, const ViewGainOptions& options) const;

  const SemanticMap& map_;
  Rig rig_;
  const GainFunction& gain_;
  Bounds workspace_;
  double max_range_;
  std::uint64_t id_;
};

}  // namespace nbv
