// The fast gain evaluator: the gain of every yaw of a set in one pass. The rig turns about the
// vertical axis only, so the voxels the UAV could see from a position do not depend on the yaw:
// rays are cast once from the position over the band of elevations the cameras cover (and only
// over the azimuths the requested yaws need), each stopping at the first occupied voxel; then for
// each yaw a voxel counts when its centre lies in some camera's field of view and range, the same
// centre test as the reference evaluator. Per-voxel gains are cached while the map revision stays
// the same: the nodes of one planning step's tree share most of their voxels, so each voxel's
// state and value are read and computed once per map revision.
//
// Approximation: rays start at the body position rather than at each camera (the rig's cameras
// sit centimetres from it), so occlusion is judged from the body centre.
#pragma once

#include <nbv/gain_function.h>
#include <nbv/services.h>

#include <cstddef>
#include <span>
#include <vector>

#include "map/parallel_view_gain.h"
#include "map/semantic_map.h"

namespace nbv {

struct PanoramaViewGainOptions {
  // Radians between neighbouring rays (elevation, and azimuth at the horizon). 0 = chosen so that
  // a voxel at max_range (or 8 m) is crossed by about two rays: 0.5 * resolution / range.
  double angular_step = 0.0;
  double max_range = 0.0;  // metres, caps every camera's range; 0 = none
};

class PanoramaViewGain : public ParallelViewGain {
 public:
  PanoramaViewGain(const SemanticMap& map, const Rig& rig, const GainFunction& gain,
                   const Bounds& workspace, const PanoramaViewGainOptions& options = {});
  ~PanoramaViewGain() override;

  void evaluate(const Vec3& position, std::span<const double> yaws, std::span<double> gains,
                const ViewGainOptions& options) const override;

  // The visible voxels' keys at (position, yaw), in key order.
  void visibleVoxels(const Vec3& position, double yaw, const ViewGainOptions& options,
                     std::vector<VoxelKey>& out) const;

  std::size_t panoramaRays() const;  // rays of a full turn
  double angularStep() const { return step_; }

 private:
  struct CameraInfo;
  struct Row {
    double cos_e, sin_e;
    int columns;
  };
  struct Scratch;
  struct Seen;

  double rangeFor(const CameraInfo& camera, const ViewGainOptions& options) const;
  // Casts the needed rays from `position` and fills scratch with the distinct voxels reached.
  void cast(const Vec3& position, std::span<const double> yaws, const ViewGainOptions& options,
            Scratch& scratch) const;
  void valueVoxels(Scratch& scratch) const;

  const SemanticMap& map_;
  const GainFunction& gain_;
  Bounds workspace_;
  PanoramaViewGainOptions options_;
  double step_ = 0.02;
  std::vector<CameraInfo> cameras_;
  std::vector<Row> rows_;
  std::uint64_t id_;  // tags this evaluator's entries in the per-thread voxel cache
};

}  // namespace nbv
