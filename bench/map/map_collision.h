// Collision checks of the UAV's bounding sphere against the semantic map (never the ground truth;
// the Bullet referee owns that). Conservative by construction: a position is free only when every
// voxel the sphere could touch is known free (or, with unknown_is_obstacle off, not occupied).
#pragma once

#include <nbv/services.h>

#include "map/semantic_map.h"

namespace nbv {

class MapCollisionChecker : public CollisionChecker {
 public:
  // The map must outlive the checker; it is read, never changed.
  explicit MapCollisionChecker(const SemanticMap& map);

  // Free when no voxel whose centre lies within radius + half a voxel diagonal of p is blocked.
  // The margin makes the test cover every voxel whose box the sphere touches (a voxel box reaches
  // at most half its diagonal from its centre), at the price of rejecting some voxels the sphere
  // only comes near. A voxel is blocked when it is occupied, or unknown (never observed, or
  // observed but neither free nor occupied) while unknown_is_obstacle is set and its centre is
  // outside the bubble ball; a voxel outside the map's key range is always blocked.
  // Voxel states are read one map block (8^3 voxels) at a time: one look-up per run of a column.
  bool pointFree(const Vec3& p, const CollisionOptions& options) const override;

  // The same test for the whole swept sphere: every voxel whose centre lies within radius + half a
  // voxel diagonal of the segment (a capsule, tested exactly per voxel centre) must be unblocked.
  // This is at least as conservative as pointFree at every point of the segment, unlike sampling.
  bool segmentFree(const Vec3& a, const Vec3& b, const CollisionOptions& options) const override;

  // The margin added to the sphere radius: half the voxel diagonal, sqrt(3)/2 * resolution.
  double margin() const;

 private:
  bool voxelBlocked(const VoxelKey& key, Occupancy occupancy,
                    const CollisionOptions& options) const;
  // Checks every voxel whose centre is within `reach` of the segment a-b.
  bool capsuleFree(const Vec3& a, const Vec3& b, double reach,
                   const CollisionOptions& options) const;

  const SemanticMap& map_;
};

}  // namespace nbv
