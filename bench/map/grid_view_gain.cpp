#include "map/gain_batch.h"
#include "map/grid_view_gain.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <limits>
#include <numbers>
#include <stdexcept>
#include <string>
#include <unordered_map>

#include "map/voxel_walk.h"

namespace nbv {
namespace {

// What one map revision knows about the voxels evaluations have valued.
struct ValueCache {
  std::uint64_t owner = 0;
  std::uint64_t revision = ~std::uint64_t(0);
  std::unordered_map<std::uint64_t, float> values;
};

ValueCache& valueCache() {
  thread_local ValueCache cache;
  return cache;
}

constexpr std::int8_t kUnset = -1;
// A voxel counts as visible from this fraction of unblocked line-of-sight on.
constexpr float kVisible = 0.5f;

}  // namespace

struct GridViewGain::Scratch {
  int nx = 0, ny = 0, nz = 0;
  VoxelKey lo;
  std::vector<float> vis;             // per grid cell: visibility in [0, 1], -1 = not yet known
  std::vector<std::int8_t> occupied;  // per grid cell: kUnset, 0, 1
  std::vector<VoxelKey> keys;         // voxels in view for some yaw, visible
  std::vector<std::uint64_t> masks;   // the yaws (bits) that see them
  std::vector<float> values;
  std::vector<float> p, probs, out;
  std::vector<std::uint8_t> observed;
  std::vector<std::size_t> pending;

  int index(int x, int y, int z) const { return (x * ny + y) * nz + z; }
};

GridViewGain::GridViewGain(const SemanticMap& map, const Rig& rig, const GainFunction& gain,
                           const Bounds& workspace, double max_range)
    : map_(map), rig_(rig), gain_(gain), workspace_(workspace), max_range_(max_range) {
  static std::atomic<std::uint64_t> next_id{1};
  id_ = next_id++;
}

double GridViewGain::rangeFor(const Camera& camera, const ViewGainOptions& options) const {
  double range = camera.intrinsics.max_range;
  if (max_range_ > 0.0) range = std::min(range, max_range_);
  if (options.max_range > 0.0) range = std::min(range, options.max_range);
  return range;
}

void GridViewGain::collect(const Vec3& position, std::span<const double> yaws,
                           const ViewGainOptions& options, Scratch& s) const {
  s.keys.clear();
  s.masks.clear();
  const KeyCoder& coder = map_.coder();
  const double res = coder.resolution();
  std::vector<std::vector<walk::Frustum>> frusta(yaws.size());
  std::vector<std::vector<Vec3>> axes(yaws.size());
  // Per camera, cos of the widest angle between its optical axis and a frustum corner, loosened
  // for points seen from the body position instead of the camera (checked beyond 1 m only).
  std::vector<double> cones;
  for (const Camera& camera : rig_.cameras) {
    const CameraIntrinsics& k = camera.intrinsics;
    const double tx = std::max(k.cx, k.width - k.cx) / k.fx,
                 ty = std::max(k.cy, k.height - k.cy) / k.fy;
    const double half = std::atan(std::sqrt(tx * tx + ty * ty));
    const double slack = std::asin(std::min(1.0, camera.body_T_camera.translation().norm()));
    cones.push_back(std::cos(std::min(std::numbers::pi, half + slack + 0.01)));
  }
  double reach = 0.0;
  for (std::size_t y = 0; y < yaws.size(); ++y) {
    const Transform world_T_body = Pose{position, yaws[y]}.transform();
    for (const Camera& camera : rig_.cameras) {
      const Transform world_T_camera = world_T_body * camera.body_T_camera;
      const double range = rangeFor(camera, options);
      // A camera with no range keeps its slot (frusta and cones are indexed alike) and sees
      // nothing.
      frusta[y].emplace_back(world_T_camera, camera.intrinsics, range);
      axes[y].push_back(world_T_camera.linear().col(2));
      reach = std::max(reach, range + (world_T_camera.translation() - position).norm());
    }
  }
  VoxelKey origin;
  if (!(reach > 0.0) || !coder.key(position, origin)) return;
  // The grid covers the reachable voxels inside the workspace grown by one voxel (lines to centres
  // in the workspace stay within half a voxel of it).
  const Vec3 grow = Vec3::Constant(res);
  const Vec3 lo_p = (position - Vec3::Constant(reach)).cwiseMax(workspace_.min - grow);
  const Vec3 hi_p = (position + Vec3::Constant(reach)).cwiseMin(workspace_.max + grow);
  if ((lo_p.array() > hi_p.array()).any()) return;
  VoxelKey hi;
  if (!coder.key(lo_p, s.lo) || !coder.key(hi_p, hi)) return;
  s.nx = hi.k[0] - s.lo.k[0] + 1;
  s.ny = hi.k[1] - s.lo.k[1] + 1;
  s.nz = hi.k[2] - s.lo.k[2] + 1;
  const std::size_t cells = std::size_t(s.nx) * s.ny * s.nz;
  s.vis.assign(cells, -1.0f);
  s.occupied.assign(cells, kUnset);
  const int ox = origin.k[0] - s.lo.k[0], oy = origin.k[1] - s.lo.k[1],
            oz = origin.k[2] - s.lo.k[2];
  const bool origin_inside = ox >= 0 && ox < s.nx && oy >= 0 && oy < s.ny && oz >= 0 && oz < s.nz;
  if (origin_inside) s.vis[std::size_t(s.index(ox, oy, oz))] = 1.0f;
  const double reach2 = reach * reach;

  auto occupiedAt = [&](int i, int x, int y, int z) {
    std::int8_t& o = s.occupied[std::size_t(i)];
    if (o == kUnset) {
      const VoxelKey k{{std::uint16_t(s.lo.k[0] + x), std::uint16_t(s.lo.k[1] + y),
                        std::uint16_t(s.lo.k[2] + z)}};
      o = map_.state(k).occupancy == Occupancy::kOccupied ? 1 : 0;
    }
    return o == 1;
  };
  // Visibility of cell (x, y, z) as a fraction: the line to the origin leaves the cell through its
  // faces towards the origin in proportion to the offsets along each axis, so the visibility is
  // the offset-weighted mean of the neighbours' visibility times their being free. Following a
  // single neighbour instead would drift off the line, staircase fashion. Memoised; recursion
  // depth is the cell's distance to the origin in cells.
  auto visibility = [&](auto&& self, int x, int y, int z) -> float {
    const int i = s.index(x, y, z);
    if (s.vis[std::size_t(i)] >= 0.0f) return s.vis[std::size_t(i)];
    const int d[3] = {ox - x, oy - y, oz - z};
    const int sum = std::abs(d[0]) + std::abs(d[1]) + std::abs(d[2]);
    float v = 0.0f;
    for (int a = 0; a < 3; ++a) {
      if (d[a] == 0) continue;
      int c[3] = {x, y, z};
      c[a] += d[a] > 0 ? 1 : -1;
      if (c[0] < 0 || c[0] >= s.nx || c[1] < 0 || c[1] >= s.ny || c[2] < 0 || c[2] >= s.nz) {
        v += float(std::abs(d[a])) / float(sum);  // outside the grid: nothing known blocks it
        continue;
      }
      const int j = s.index(c[0], c[1], c[2]);
      if (occupiedAt(j, c[0], c[1], c[2])) continue;
      v += float(std::abs(d[a])) / float(sum) * self(self, c[0], c[1], c[2]);
    }
    s.vis[std::size_t(i)] = v;
    return v;
  };
  auto visibleAt = [&](int x, int y, int z) { return visibility(visibility, x, y, z) >= kVisible; };

  for (int x = 0; x < s.nx; ++x)
    for (int y = 0; y < s.ny; ++y)
      for (int z = 0; z < s.nz; ++z) {
        const VoxelKey key{{std::uint16_t(s.lo.k[0] + x), std::uint16_t(s.lo.k[1] + y),
                            std::uint16_t(s.lo.k[2] + z)}};
        const Vec3 centre = coder.centre(key);
        if ((centre - position).squaredNorm() > reach2 || !workspace_.contains(centre)) continue;
        std::uint64_t mask = 0;
        const Vec3 w = centre - position;
        const double w_norm = w.norm();
        for (std::size_t q = 0; q < yaws.size(); ++q)
          for (std::size_t c = 0; c < frusta[q].size(); ++c) {
            // Cheap cone test first: the frustum lies inside a cone around the optical axis.
            if (w_norm > 1.0 && w.dot(axes[q][c]) < cones[c] * w_norm) continue;
            if (frusta[q][c].contains(centre)) {
              mask |= std::uint64_t(1) << q;
              break;
            }
          }
        if (!mask) continue;
        if (!visibleAt(x, y, z)) continue;
        s.keys.push_back(key);
        s.masks.push_back(mask);
      }
}

void GridViewGain::evaluate(const Vec3& position, std::span<const double> yaws,
                            std::span<double> gains, const ViewGainOptions& options) const {
  if (yaws.size() != gains.size())
    throw std::invalid_argument("GridViewGain::evaluate: " + std::to_string(yaws.size()) +
                                " yaws but " + std::to_string(gains.size()) + " gain slots");
  thread_local Scratch s;
  ValueCache& cache = valueCache();
  if (cache.owner != id_ || cache.revision != map_.revision() || cache.values.size() > (1u << 22)) {
    cache.owner = id_;
    cache.revision = map_.revision();
    cache.values.clear();
  }
  for (std::size_t start = 0; start < yaws.size(); start += 64) {
    const std::size_t n_yaws = std::min<std::size_t>(64, yaws.size() - start);
    collect(position, yaws.subspan(start, n_yaws), options, s);
    // Values: cached ones, then the rest in one batch.
    s.values.assign(s.keys.size(), 0.0f);
    s.pending.clear();
    for (std::size_t i = 0; i < s.keys.size(); ++i) {
      auto it = cache.values.find(s.keys[i].packed());
      if (it != cache.values.end())
        s.values[i] = it->second;
      else
        s.pending.push_back(i);
    }
    if (!s.pending.empty()) {
      const bool semantics = gain_.needsClassProbabilities();
      const std::size_t k_n = std::size_t(map_.numClasses());
      const std::size_t n = s.pending.size();
      s.p.resize(n);
      s.observed.resize(n);
      s.probs.resize(semantics ? n * k_n : 0);
      for (std::size_t j = 0; j < n; ++j) {
        const VoxelKey& key = s.keys[s.pending[j]];
        const VoxelState st = map_.state(key);
        s.p[j] = st.p_occupied;
        s.observed[j] = st.observed ? 1 : 0;
        if (semantics)
          map_.classProbabilities(key, std::span<float>(s.probs.data() + j * k_n, k_n));
      }
      evaluateGain(gain_, s.p, s.observed, semantics ? s.probs.data() : nullptr, int(k_n),
                   map_.coder().resolution(), s.out);
      for (std::size_t j = 0; j < n; ++j) {
        s.values[s.pending[j]] = s.out[j];
        cache.values.emplace(s.keys[s.pending[j]].packed(), s.out[j]);
      }
    }
    for (std::size_t q = 0; q < n_yaws; ++q) {
      double sum = 0.0;
      const std::uint64_t bit = std::uint64_t(1) << q;
      for (std::size_t i = 0; i < s.keys.size(); ++i)
        if (s.masks[i] & bit) sum += s.values[i];
      gains[start + q] = sum;
    }
  }
}

void GridViewGain::visibleVoxels(const Vec3& position, double yaw, const ViewGainOptions& options,
                                 std::vector<VoxelKey>& out) const {
  Scratch s;
  const double yaws[1] = {yaw};
  collect(position, yaws, options, s);
  out = s.keys;  // grid order is key order
}

}  // namespace nbv
