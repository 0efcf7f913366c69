#include "map/reference_view_gain.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "map/gain_batch.h"
#include "map/voxel_walk.h"

namespace nbv {

double sumGain(const SemanticMap& map, const GainFunction& gain, std::span<const VoxelKey> keys) {
  if (keys.empty()) return 0.0;
  GainInputs in;
  for (const VoxelKey& key : keys) in.add(map, gain, key, map.state(key));
  std::vector<float> values;
  in.evaluate(map, gain, values);
  double sum = 0.0;
  for (float v : values) sum += v;
  return sum;
}

ReferenceViewGain::ReferenceViewGain(const SemanticMap& map, const Rig& rig,
                                     const GainFunction& gain, const Bounds& workspace,
                                     double max_range)
    : map_(map), rig_(rig), gain_(gain), workspace_(workspace), max_range_(max_range) {}

double ReferenceViewGain::rangeFor(const Camera& camera, const ViewGainOptions& options) const {
  double range = camera.intrinsics.max_range;
  if (max_range_ > 0.0) range = std::min(range, max_range_);
  if (options.max_range > 0.0) range = std::min(range, options.max_range);
  return range;
}

void ReferenceViewGain::visibleVoxels(const Vec3& position, double yaw,
                                      const ViewGainOptions& options,
                                      std::vector<VoxelKey>& out) const {
  out.clear();
  const KeyCoder& coder = map_.coder();
  const Transform world_T_body = Pose{position, yaw}.transform();
  std::vector<walk::Frustum> frusta;
  double reach = 0.0;
  for (const Camera& camera : rig_.cameras) {
    const Transform world_T_camera = world_T_body * camera.body_T_camera;
    const double range = rangeFor(camera, options);
    frusta.emplace_back(world_T_camera, camera.intrinsics, range);
    reach = std::max(reach, range + (world_T_camera.translation() - position).norm());
  }
  const Vec3 lo_p = (position - Vec3::Constant(reach)).cwiseMax(workspace_.min);
  const Vec3 hi_p = (position + Vec3::Constant(reach)).cwiseMin(workspace_.max);
  if ((lo_p.array() > hi_p.array()).any()) return;
  VoxelKey lo, hi;
  if (!coder.key(lo_p, lo) || !coder.key(hi_p, hi)) return;
  for (int x = lo.k[0]; x <= hi.k[0]; ++x)
    for (int y = lo.k[1]; y <= hi.k[1]; ++y)
      for (int z = lo.k[2]; z <= hi.k[2]; ++z) {
        const VoxelKey key{{std::uint16_t(x), std::uint16_t(y), std::uint16_t(z)}};
        const Vec3 centre = coder.centre(key);
        if (!workspace_.contains(centre)) continue;
        for (const walk::Frustum& f : frusta) {
          if (!f.contains(centre)) continue;
          // nbvplanner's visibility test: the line from the camera to the voxel centre must not
          // cross an occupied voxel before reaching it (the voxel itself may be occupied).
          const Vec3 d = centre - f.origin;
          const double length = d.norm();
          bool blocked = false;
          walk::ray(coder, f.origin, d / length, length, [&](const VoxelKey& k) {
            if (k == key) return false;
            if (map_.state(k).occupancy == Occupancy::kOccupied) {
              blocked = true;
              return false;
            }
            return true;
          });
          if (!blocked) {
            out.push_back(key);
            break;
          }
        }
      }
}

void ReferenceViewGain::evaluate(const Vec3& position, std::span<const double> yaws,
                                 std::span<double> gains, const ViewGainOptions& options) const {
  if (yaws.size() != gains.size())
    throw std::invalid_argument("ReferenceViewGain::evaluate: " + std::to_string(yaws.size()) +
                                " yaws but " + std::to_string(gains.size()) + " gain slots");
  std::vector<VoxelKey> keys;
  for (std::size_t i = 0; i < yaws.size(); ++i) {
    visibleVoxels(position, yaws[i], options, keys);
    gains[i] = sumGain(map_, gain_, keys);
  }
}

}  // namespace nbv
