// The read-only map view handed to plugins (nbv::MapView): queries and OctoMap-style ray traversal
// over a SemanticMap, limited to nothing but reading. The workspace bounds travel with it so
// planners and gains know where exploration counts.
#pragma once

#include <nbv/services.h>

#include "map/semantic_map.h"

namespace nbv {

class SemanticMapView : public MapView {
 public:
  SemanticMapView(const SemanticMap& map, const Bounds& workspace)
      : map_(map), workspace_(workspace) {}

  double resolution() const override { return map_.coder().resolution(); }
  const ClassSet& classes() const override { return map_.config().classes; }
  Bounds workspace() const override { return workspace_; }
  std::uint64_t revision() const override { return map_.revision(); }
  void query(std::span<const Vec3> points, std::span<VoxelState> out) const override;
  bool classProbabilities(const Vec3& p, std::span<float> out) const override;
  // computeRayKeys order (origin's voxel first), then the end voxel, which OctoMap's traversal
  // leaves out. Points outside the key range visit nothing.
  std::size_t traverse(const Vec3& origin, const Vec3& end, const RayVisitor& visit) const override;

 private:
  const SemanticMap& map_;
  Bounds workspace_;
};

}  // namespace nbv
