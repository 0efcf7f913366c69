#include "map/view_gain.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include "map/gain_batch.h"
#include "map/voxel_walk.h"

namespace nbv {
namespace {

// The gain's walk (end voxel included, early stop, double precision) is shared with the other
// evaluators; the map's own traversal keeps OctoMap's float quirks for fusion.
template <typename Visit>
void walkRay(const KeyCoder& coder, const Vec3& o, const Vec3& d, double length, Visit&& visit) {
  walk::ray(coder, o, d, length, std::forward<Visit>(visit));
}

using walk::clipToBox;

}  // namespace

// Per-call working memory: an open-addressing table from packed voxel key to its entry, so each
// voxel's state is read from the map once per yaw however many rays cross it.
struct MapViewGain::Scratch {
  struct Entry {
    VoxelKey key;
    VoxelState state;
    bool counted = false;  // centre inside the workspace
  };
  static constexpr std::uint64_t kEmpty = ~std::uint64_t(0);

  std::vector<std::uint64_t> slots_key;
  std::vector<std::uint32_t> slots_index;
  std::vector<Entry> entries;

  void clear() {
    entries.clear();
    if (slots_key.empty())
      resize(1u << 14);
    else
      std::fill(slots_key.begin(), slots_key.end(), kEmpty);
  }
  // Index of the entry for `key`, or -1 after reserving a slot the caller must fill with add().
  long find(std::uint64_t packed, std::size_t& slot) const {
    const std::size_t mask = slots_key.size() - 1;
    std::size_t i = std::size_t((packed * 0x9E3779B97F4A7C15ull) >> 20) & mask;
    while (slots_key[i] != kEmpty) {
      if (slots_key[i] == packed) return long(slots_index[i]);
      i = (i + 1) & mask;
    }
    slot = i;
    return -1;
  }
  const Entry& add(std::size_t slot, std::uint64_t packed, const Entry& entry) {
    slots_key[slot] = packed;
    slots_index[slot] = std::uint32_t(entries.size());
    entries.push_back(entry);
    if (2 * entries.size() > slots_key.size()) rehash();
    return entries.back();
  }

 private:
  void resize(std::size_t n) {
    slots_key.assign(n, kEmpty);
    slots_index.assign(n, 0);
  }
  void rehash() {
    resize(slots_key.size() * 2);
    for (std::size_t e = 0; e < entries.size(); ++e) {
      std::size_t slot = 0;
      const std::uint64_t packed = entries[e].key.packed();
      find(packed, slot);
      slots_key[slot] = packed;
      slots_index[slot] = std::uint32_t(e);
    }
  }
};

MapViewGain::MapViewGain(const SemanticMap& map, const Rig& rig, const GainFunction& gain,
                         const Bounds& workspace, const MapViewGainOptions& options)
    : map_(map), gain_(gain), workspace_(workspace), options_(options) {
  if (options.ray_stride < 1)
    throw std::invalid_argument("MapViewGain: ray_stride must be at least 1, got " +
                                std::to_string(options.ray_stride));
  const int s = options.ray_stride;
  for (const Camera& camera : rig.cameras) {
    const CameraIntrinsics& k = camera.intrinsics;
    if (k.width <= 0 || k.height <= 0 || !(k.fx > 0.0) || !(k.fy > 0.0))
      throw std::invalid_argument("MapViewGain: camera '" + camera.name +
                                  "' needs positive width, height, fx and fy");
    CameraRays rays;
    rays.body_T_camera = camera.body_T_camera;
    rays.max_range = k.max_range;
    // The centre pixel of each s x s block, through the pixel's centre (x + 0.5, y + 0.5), the
    // renderer's convention.
    for (int y = s / 2; y < k.height; y += s)
      for (int x = s / 2; x < k.width; x += s)
        rays.directions.push_back(
            Vec3((x + 0.5 - k.cx) / k.fx, (y + 0.5 - k.cy) / k.fy, 1.0).normalized());
    cameras_.push_back(std::move(rays));
  }
}

std::size_t MapViewGain::rayCount() const {
  std::size_t n = 0;
  for (const auto& c : cameras_) n += c.directions.size();
  return n;
}

double MapViewGain::rangeFor(const CameraRays& camera, const ViewGainOptions& options) const {
  double range = camera.max_range;
  if (options_.max_range > 0.0) range = std::min(range, options_.max_range);
  if (options.max_range > 0.0) range = std::min(range, options.max_range);
  return range;
}

void MapViewGain::collect(const Vec3& position, double yaw, const ViewGainOptions& options,
                          Scratch& scratch) const {
  scratch.clear();
  const KeyCoder& coder = map_.coder();
  // A voxel whose centre is in the workspace lies inside the workspace grown by half a voxel, so
  // a ray can stop where it leaves that box: a straight ray never comes back into a convex box.
  const Vec3 grow = Vec3::Constant(0.5 * coder.resolution());
  const Vec3 lo = workspace_.min - grow;
  const Vec3 hi = workspace_.max + grow;
  const Transform world_T_body = Pose{position, yaw}.transform();

  for (const CameraRays& camera : cameras_) {
    const Transform world_T_camera = world_T_body * camera.body_T_camera;
    const Vec3 origin = world_T_camera.translation();
    const Eigen::Matrix3d rotation = world_T_camera.linear();
    const double range = rangeFor(camera, options);
    if (!(range > 0.0)) continue;
    for (const Vec3& direction_camera : camera.directions) {
      const Vec3 d = rotation * direction_camera;
      double t0, t1;
      if (!clipToBox(origin, d, lo, hi, t0, t1) || t1 < 0.0 || t0 > range) continue;
      const double length = std::min(range, t1);
      walkRay(coder, origin, d, length, [&](const VoxelKey& key) {
        const std::uint64_t packed = key.packed();
        std::size_t slot = 0;
        const long index = scratch.find(packed, slot);
        if (index >= 0)
          return scratch.entries[std::size_t(index)].state.occupancy != Occupancy::kOccupied;
        Scratch::Entry entry;
        entry.key = key;
        entry.state = map_.state(key);
        entry.counted = workspace_.contains(coder.centre(key));
        return scratch.add(slot, packed, entry).state.occupancy != Occupancy::kOccupied;
      });
    }
  }
}

void MapViewGain::visibleVoxels(const Vec3& position, double yaw, const ViewGainOptions& options,
                                std::vector<VoxelKey>& out) const {
  Scratch scratch;
  collect(position, yaw, options, scratch);
  out.clear();
  for (const auto& e : scratch.entries)
    if (e.counted) out.push_back(e.key);
}

void MapViewGain::evaluate(const Vec3& position, std::span<const double> yaws,
                           std::span<double> gains, const ViewGainOptions& options) const {
  if (yaws.size() != gains.size())
    throw std::invalid_argument("MapViewGain::evaluate: " + std::to_string(yaws.size()) +
                                " yaws but " + std::to_string(gains.size()) + " gain slots");
  thread_local Scratch scratch;
  thread_local GainInputs in;
  thread_local std::vector<float> values;
  for (std::size_t y = 0; y < yaws.size(); ++y) {
    collect(position, yaws[y], options, scratch);
    in.clear();
    for (const auto& e : scratch.entries)
      if (e.counted) in.add(map_, gain_, e.key, e.state);
    in.evaluate(map_, gain_, values);
    double sum = 0.0;
    for (float v : values) sum += v;
    gains[y] = sum;
  }
}

}  // namespace nbv
