#include "map/grid_view_gain.h"

#include <algorithm>
#include <array>
#include <atomic>
#include <cmath>
#include <limits>
#include <memory>
#include <numbers>
#include <stdexcept>
#include <string>

#include "map/gain_batch.h"
#include "map/voxel_blocks.h"
#include "map/voxel_walk.h"

namespace nbv {
namespace {

constexpr int kBrickShift = kBlockShift;  // a brick is one map block
constexpr int kBrickSide = 1 << kBrickShift;
constexpr int kBrickVoxels = kBrickSide * kBrickSide * kBrickSide;
// Bricks kept per thread before the cache starts afresh (about 2.5 KB each).
constexpr std::size_t kMaxBricks = 1u << 14;
// Largest brick table (one int32 per brick of the workspace); bigger workspaces are not cached.
constexpr std::size_t kMaxTable = 1u << 24;

constexpr std::uint8_t kAny = 1;  // some monotone lattice path from the origin is free
constexpr std::uint8_t kAll = 2;  // every one is

// Centres this close (metres) to a frustum bound, or columns this close to a side plane (relative),
// get the reference's own test: the closed form and the test may round differently there.
constexpr double kBoundEps = 1e-7;
constexpr double kSideEps = 1e-9;

// Columns nearer the body than this see every view (the gate's margin grows near the body).
constexpr double kGateRadius = 2.0;
constexpr int kGateBins = 256;

// atan2 within 1e-5 rad (a minimax polynomial on [0, 1] and octant symmetry); the gate's margin
// covers the error.
double fastAtan2(double y, double x) {
  const double ax = std::abs(x), ay = std::abs(y);
  const double mx = std::max(ax, ay), mn = std::min(ax, ay);
  if (mx == 0.0) return 0.0;
  const double a = mn / mx, s = a * a;
  double r = ((-0.0464964749 * s + 0.15931422) * s - 0.327622764) * s * a + a;
  if (ay > ax) r = 0.5 * std::numbers::pi - r;
  if (x < 0.0) r = std::numbers::pi - r;
  return y < 0.0 ? -r : r;
}

int brickIndex(int x, int y, int z) {
  constexpr int m = kBrickSide - 1;
  return (x & m) | ((y & m) << kBrickShift) | ((z & m) << (2 * kBrickShift));
}

// Occupancy and gain values of 8^3 voxels, read from the map once per revision.
struct Brick {
  std::array<std::uint8_t, kBrickVoxels> occupied;
  std::array<float, kBrickVoxels> value;  // NaN until valued
};

// Per thread: the bricks of the workspace (grown by one voxel) one evaluator has touched at one
// map revision, in a dense table of brick indices.
struct BrickCache {
  std::uint64_t owner = 0;
  std::uint64_t revision = ~std::uint64_t(0);
  int base[3] = {0, 0, 0};  // key of the table's first voxel (multiples of 8)
  int dims[3] = {0, 0, 0};  // table size in bricks
  std::vector<std::int32_t> table;
  std::vector<std::size_t> used;  // table entries set, for a cheap reset
  std::vector<std::unique_ptr<Brick>> pool;
  std::size_t pool_used = 0;

  void reset() {
    for (std::size_t slot : used) table[slot] = -1;
    used.clear();
    pool_used = 0;
  }
};

BrickCache& brickCache() {
  thread_local BrickCache cache;
  return cache;
}

GridViewGainStats& stats() {
  thread_local GridViewGainStats s;
  return s;
}

// One camera at one yaw: the reference's frustum, and for a level camera the terms of the
// closed-form column test.
struct View {
  walk::Frustum frustum;
  std::uint32_t yaw = 0;
  bool level = false;
  double ox = 0, oy = 0, oz = 0;  // camera centre
  double xx = 0, xy = 0;          // camera x axis, horizontal part
  double zx = 0, zy = 0;          // optical axis, horizontal part
  double yx = 0, yy = 0, yz = 0;  // camera y axis (yz < 0: image rows go down)
  double fx = 0, fy = 0, cx = 0, cy = 0, width = 0, height = 0, range2 = 0;
  // Level cameras: the image rows bound the height over the camera, wz, by
  // c_z * k_lo + a * k_a < wz <= c_z * k_hi + a * k_a (a: the camera y axis's horizontal part . w).
  double k_hi = 0, k_lo = 0, k_a = 0;
};

struct Interval {
  std::uint32_t yaw;
  int k0, k1;  // local z indices, inclusive
};

}  // namespace

struct GridViewGain::Scratch {
  int nx = 0, ny = 0, nz = 0;
  VoxelKey lo;
  std::vector<std::uint8_t> occupied;   // per local cell (filled for the cells in reach)
  std::vector<std::uint8_t> eff_flags;  // kAny | kAll as a successor sees them (0 if occupied)
  std::vector<float> eff_fraction;      // share of free paths as a successor sees it
  std::vector<float> vis_value;         // gain when visible, 0 when not, NaN while pending
  std::vector<std::uint8_t> vis;        // visible
  struct Column {
    std::size_t base;  // cell index of z = 0
    int x, y;
    std::uint32_t iv0, iv1;  // its intervals in `intervals`
  };
  std::vector<Column> columns;  // with some interval, in pass order
  std::vector<Interval> intervals;
  std::vector<Interval> column_views;  // one column's per-view intervals, before merging
  std::vector<View> views;
  std::vector<std::uint64_t> gate;  // per azimuth bin, the views that may see it
  std::vector<float> own_fraction;
  std::vector<double> prefix;  // one column's running sums
  std::vector<std::uint8_t> own_flags, need;
  std::vector<Brick*> column_bricks;
  std::vector<float> neutral_fraction;
  std::vector<std::uint8_t> neutral_flags;
  // Voxels visible but not valued yet: cell index, key, cache slot.
  std::vector<std::size_t> pending;
  std::vector<VoxelKey> pending_key;
  std::vector<float*> pending_slot;
  std::vector<float> pending_weight;  // what a pending voxel's value counts with
  GainInputs inputs;
  std::vector<float> out;
  std::vector<float> inverse;  // 1 / n
  float weight = 1.0f;
};

GridViewGain::GridViewGain(const SemanticMap& map, const Rig& rig, const GainFunction& gain,
                           const Bounds& workspace, double max_range,
                           const GridVisibility& visibility)
    : map_(map),
      rig_(rig),
      gain_(gain),
      workspace_(workspace),
      max_range_(max_range),
      visibility_(visibility) {
  if (!(visibility.hidden >= 0.0f && visibility.visible <= 1.0f &&
        visibility.hidden <= visibility.visible))
    throw std::invalid_argument(
        "GridViewGain: visibility thresholds need 0 <= hidden <= visible <= 1, got hidden " +
        std::to_string(visibility.hidden) + ", visible " + std::to_string(visibility.visible));
  if (visibility.stride < 1)
    throw std::invalid_argument("GridViewGain: stride must be at least 1, got " +
                                std::to_string(visibility.stride));
  static std::atomic<std::uint64_t> next_id{1};
  id_ = next_id++;
}

GridViewGain::~GridViewGain() = default;

GridViewGainStats GridViewGain::lastStats() { return stats(); }

double GridViewGain::rangeFor(const Camera& camera, const ViewGainOptions& options) const {
  double range = camera.intrinsics.max_range;
  if (max_range_ > 0.0) range = std::min(range, max_range_);
  if (options.max_range > 0.0) range = std::min(range, options.max_range);
  return range;
}

void GridViewGain::collect(const Vec3& position, std::span<const double> yaws,
                           const ViewGainOptions& options, bool skip_zero, Scratch& s) const {
  GridViewGainStats& st = stats();
  st = {};
  s.columns.clear();
  s.intervals.clear();
  s.pending.clear();
  s.pending_key.clear();
  s.pending_slot.clear();
  s.pending_weight.clear();
  s.weight = float(visibility_.stride * visibility_.stride * visibility_.stride);
  const KeyCoder& coder = map_.coder();
  const double res = coder.resolution();

  // The brick cache of this thread, for this evaluator and map revision.
  BrickCache& cache = brickCache();
  if (cache.owner != id_ || cache.revision != map_.revision() || cache.pool_used > kMaxBricks) {
    cache.reset();
    if (cache.owner != id_) {
      cache.table.clear();
      VoxelKey a, b;
      const Vec3 grow = Vec3::Constant(res);
      if (coder.key(workspace_.min - grow, a) && coder.key(workspace_.max + grow, b)) {
        std::size_t n = 1;
        for (int i = 0; i < 3; ++i) {
          cache.base[i] = a.k[i] & ~(kBrickSide - 1);
          cache.dims[i] = ((b.k[i] - cache.base[i]) >> kBrickShift) + 1;
          n *= std::size_t(cache.dims[i]);
        }
        if (n <= kMaxTable) cache.table.assign(n, -1);
      }
    }
    cache.owner = id_;
    cache.revision = map_.revision();
  }
  auto occupiedAt = [&](const VoxelKey& k) {
    return map_.state(k).occupancy == Occupancy::kOccupied;
  };
  // The brick holding key (x, y, z), read from the map if new; null outside the table.
  auto brickAt = [&](int x, int y, int z) -> Brick* {
    if (cache.table.empty()) return nullptr;
    const int bx = (x - cache.base[0]) >> kBrickShift, by = (y - cache.base[1]) >> kBrickShift,
              bz = (z - cache.base[2]) >> kBrickShift;
    if (x < cache.base[0] || y < cache.base[1] || z < cache.base[2] || bx >= cache.dims[0] ||
        by >= cache.dims[1] || bz >= cache.dims[2])
      return nullptr;
    const std::size_t slot = (std::size_t(bx) * cache.dims[1] + by) * cache.dims[2] + bz;
    std::int32_t& index = cache.table[slot];
    if (index < 0) {
      if (cache.pool_used == cache.pool.size()) cache.pool.push_back(std::make_unique<Brick>());
      Brick& brick = *cache.pool[cache.pool_used];
      const int x0 = x & ~(kBrickSide - 1), y0 = y & ~(kBrickSide - 1), z0 = z & ~(kBrickSide - 1);
      // A brick is one map block: one block look-up for its voxels.
      const SemanticMap::BlockView block =
          map_.blockView(VoxelKey{{std::uint16_t(x0), std::uint16_t(y0), std::uint16_t(z0)}});
      for (int v = 0; v < kBrickVoxels; ++v) {
        const VoxelKey k{{std::uint16_t(x0 + (v & 7)), std::uint16_t(y0 + ((v >> 3) & 7)),
                          std::uint16_t(z0 + (v >> 6))}};
        brick.occupied[std::size_t(v)] = block.occupancy(k) == Occupancy::kOccupied;
      }
      brick.value.fill(std::numeric_limits<float>::quiet_NaN());
      index = std::int32_t(cache.pool_used++);
      cache.used.push_back(slot);
      ++st.bricks_filled;
    }
    return cache.pool[std::size_t(index)].get();
  };
  auto occupiedKey = [&](const VoxelKey& k) {
    if (Brick* b = brickAt(k.k[0], k.k[1], k.k[2]))
      return b->occupied[std::size_t(brickIndex(k.k[0], k.k[1], k.k[2]))] != 0;
    return occupiedAt(k);
  };

  // One view per (yaw, camera).
  const std::size_t n_cams = rig_.cameras.size();
  s.views.clear();
  double reach = 0.0;
  for (std::size_t y = 0; y < yaws.size(); ++y) {
    const Transform world_T_body = Pose{position, yaws[y]}.transform();
    for (const Camera& camera : rig_.cameras) {
      const Transform world_T_camera = world_T_body * camera.body_T_camera;
      const double range = rangeFor(camera, options);
      const CameraIntrinsics& k = camera.intrinsics;
      // A camera with no range keeps its slot and sees nothing.
      View v{walk::Frustum(world_T_camera, k, range)};
      v.yaw = std::uint32_t(y);
      const Eigen::Matrix3d r = world_T_camera.linear();
      const Vec3 o = world_T_camera.translation();
      v.ox = o.x();
      v.oy = o.y();
      v.oz = o.z();
      v.xx = r(0, 0);
      v.xy = r(1, 0);
      v.yx = r(0, 1);
      v.yy = r(1, 1);
      v.yz = r(2, 1);
      v.zx = r(0, 2);
      v.zy = r(1, 2);
      v.level = std::abs(r(2, 0)) < 1e-12 && std::abs(r(2, 2)) < 1e-12 && r(2, 1) < -0.5 &&
                k.fx > 0.0 && k.fy > 0.0;
      v.fx = k.fx;
      v.fy = k.fy;
      v.cx = k.cx;
      v.cy = k.cy;
      v.width = k.width;
      v.height = k.height;
      v.range2 = range * range;
      if (v.level) {
        v.k_hi = -v.cy / (v.fy * v.yz);
        v.k_lo = (v.height - v.cy) / (v.fy * v.yz);
        v.k_a = -1.0 / v.yz;
      }
      s.views.push_back(v);
      reach = std::max(reach, range + (o - position).norm());
    }
  }
  if (!(reach > 0.0) || yaws.empty() || n_cams == 0) return;
  // Azimuth gate: per bin of azimuth from the body, the views whose horizontal wedge may hold a
  // column at least kGateRadius away (widened by the camera's offset from the body and a bin).
  const bool gated = s.views.size() <= 64;
  s.gate.assign(kGateBins, 0);
  if (gated) {
    const double bin = 2.0 * std::numbers::pi / kGateBins;
    for (std::size_t i = 0; i < s.views.size(); ++i) {
      const View& v = s.views[i];
      const std::uint64_t bit = std::uint64_t(1) << i;
      const double off = std::hypot(v.ox - position.x(), v.oy - position.y());
      const double half_l = std::atan(v.cx / v.fx), half_r = std::atan((v.width - v.cx) / v.fx);
      if (!v.level || off >= kGateRadius || half_l + half_r >= std::numbers::pi - 0.1) {
        for (auto& m : s.gate) m |= bit;
        continue;
      }
      // Camera x points right: the image's left edge lies counter-clockwise of the axis.
      const double axis = std::atan2(v.zy, v.zx);
      const double margin = std::asin(off / kGateRadius) + bin + 1e-3;
      const double from = axis - half_r - margin, to = axis + half_l + margin;
      const int b0 = int(std::floor((from + std::numbers::pi) / bin));
      const int b1 = int(std::floor((to + std::numbers::pi) / bin));
      for (int b = b0; b <= b1; ++b)
        s.gate[std::size_t(((b % kGateBins) + kGateBins) % kGateBins)] |= bit;
    }
  }
  const std::uint64_t all_views =
      s.views.size() >= 64 ? ~std::uint64_t(0) : (std::uint64_t(1) << s.views.size()) - 1;
  // The local grid covers the reachable voxels inside the workspace grown by one voxel (lines to
  // centres in the workspace cross voxels at most half a voxel outside it).
  const Vec3 grow = Vec3::Constant(res);
  const Vec3 lo_p = (position - Vec3::Constant(reach)).cwiseMax(workspace_.min - grow);
  const Vec3 hi_p = (position + Vec3::Constant(reach)).cwiseMin(workspace_.max + grow);
  if ((lo_p.array() > hi_p.array()).any()) return;
  VoxelKey hi;
  if (!coder.key(lo_p, s.lo) || !coder.key(hi_p, hi)) return;
  s.nx = hi.k[0] - s.lo.k[0] + 1;
  s.ny = hi.k[1] - s.lo.k[1] + 1;
  s.nz = hi.k[2] - s.lo.k[2] + 1;
  const int n[3] = {s.nx, s.ny, s.nz};
  const std::size_t cells = std::size_t(s.nx) * s.ny * s.nz;
  if (s.occupied.size() < cells) {
    // Always finite: a weight-0 term reads them.
    s.occupied.resize(cells, 0);
    s.eff_flags.resize(cells, 0);
    s.eff_fraction.resize(cells, 0.0f);
    s.vis_value.resize(cells, 0.0f);
    s.vis.resize(cells, 0);
  }
  const std::size_t nzs = std::size_t(s.nz);
  s.own_fraction.assign(nzs, 0.0f);
  s.own_flags.assign(nzs, 0);
  s.need.assign(nzs, 0);
  s.prefix.resize(nzs + 1);
  s.neutral_fraction.assign(nzs, 0.0f);
  s.neutral_flags.assign(nzs, kAll);

  // Per axis: voxel centres relative to the position, whether they are inside the workspace,
  // and the walk order outward from the origin's voxel.
  VoxelKey origin_key;
  coder.key(position, origin_key);
  int o[3];
  bool origin_inside = true;
  std::vector<double> rel[3], abs_centre[3];
  std::vector<std::uint8_t> in_ws[3];  // centre inside the workspace and on the sample lattice
  std::vector<int> order[3];
  for (int a = 0; a < 3; ++a) {
    o[a] = int(origin_key.k[a]) - int(s.lo.k[a]);
    origin_inside = origin_inside && o[a] >= 0 && o[a] < n[a];
    rel[a].resize(std::size_t(n[a]));
    abs_centre[a].resize(std::size_t(n[a]));
    in_ws[a].resize(std::size_t(n[a]));
    for (int i = 0; i < n[a]; ++i) {
      const double c = coder.centre(std::uint16_t(s.lo.k[a] + i));
      abs_centre[a][std::size_t(i)] = c;
      rel[a][std::size_t(i)] = c - position[a];
      in_ws[a][std::size_t(i)] = c >= workspace_.min[a] && c <= workspace_.max[a] &&
                                 (s.lo.k[a] + i) % visibility_.stride == 0;
    }
    const int start = std::clamp(o[a], 0, n[a] - 1);
    for (int i = start; i < n[a]; ++i) order[a].push_back(i);
    for (int i = start - 1; i >= 0; --i) order[a].push_back(i);
  }
  const int oz = std::clamp(o[2], 0, s.nz - 1);
  const int total = n[0] + n[1] + n[2];
  if (int(s.inverse.size()) < total + 1) {
    s.inverse.resize(std::size_t(total) + 1);
    for (int i = 1; i <= total; ++i) s.inverse[std::size_t(i)] = 1.0f / float(i);
  }
  const double reach2 = reach * reach;
  // The pass covers a slightly larger ball than the candidates: every voxel a candidate's lattice
  // paths or exact ray cross lies in it.
  const double pass2 = (reach + res) * (reach + res);
  const std::size_t sx = std::size_t(s.ny) * s.nz, sy = std::size_t(s.nz);
  const double* zc = abs_centre[2].data();
  const double inv_res = 1.0 / res;
  const double* rz = rel[2].data();

  auto lineFree = [&](const Vec3& centre, const VoxelKey& target) {
    ++st.rays;
    const Vec3 d = centre - position;
    const double length = d.norm();
    bool blocked = false;
    walk::ray(coder, position, d / length, length, [&](const VoxelKey& k) {
      if (k == target) return false;
      const int lx = int(k.k[0]) - s.lo.k[0], ly = int(k.k[1]) - s.lo.k[1],
                lz = int(k.k[2]) - s.lo.k[2];
      const bool occ =
          (unsigned(lx) < unsigned(s.nx) && unsigned(ly) < unsigned(s.ny) &&
           unsigned(lz) < unsigned(s.nz))
              ? s.occupied[std::size_t(lx) * sx + std::size_t(ly) * sy + std::size_t(lz)] != 0
              : occupiedKey(k);
      if (occ) {
        blocked = true;
        return false;
      }
      return true;
    });
    return !blocked;
  };
  // lineFree from inside the local grid: the same walk (the same start, steps and comparisons in
  // the same double arithmetic, so the same voxels) on local cell indices, its state in registers
  // and the axis chosen without branches (the choice is unpredictable).
  const std::uint8_t* occ_all = s.occupied.data();
  const std::uint8_t* eff_all = s.eff_flags.data();
  auto lineFreeLocal = [&](const Vec3& centre, const VoxelKey& target, std::size_t target_cell) {
    const Vec3 d = centre - position;
    const double length = d.norm();
    const Vec3 dir = d / length;
    walk::WalkStart w = walk::walkStart(origin_key, position, dir, res);
    int* step = w.step;
    double* t_max = w.t_max;
    const double* t_delta = w.t_delta;
    // Steps left per axis to the target's voxel (the walk never passes it on an axis; should it,
    // the count goes negative and the walk starts over as lineFree).
    const int lt[3] = {int(target.k[0]) - s.lo.k[0], int(target.k[1]) - s.lo.k[1],
                       int(target.k[2]) - s.lo.k[2]};
    int left[3];
    for (int i = 0; i < 3; ++i) left[i] = std::abs(lt[i] - o[i]);
    // Skip the free start of the walk. A voxel u whose every lattice path from the origin and
    // itself are free (eff kAll) means the whole key box between the origin's voxel and u is free.
    // Such voxels on the line are a prefix of it (the boxes nest), found by bisection; the walk
    // then takes every step before t_skip (a voxel short of u) axis by axis: the same additions in
    // the same order per axis give the same state as the merged walk. The walk's voxels are
    // monotone per axis, so they all lie in the box when its last one does, which is checked:
    // then they are free and the result is the same. Probes only read voxels in the key box
    // between the origin and the target, whose flags this pass has set (their columns come first
    // in pass order), whatever the rounding of the probe point.
    const double lo_c[3] = {coder.centre(s.lo.k[0]) - 0.5 * res,
                            coder.centre(s.lo.k[1]) - 0.5 * res,
                            coder.centre(s.lo.k[2]) - 0.5 * res};
    int box[3] = {o[0], o[1], o[2]};
    auto freeBoxAt = [&](double t, int* u) {
      for (int i = 0; i < 3; ++i) {
        u[i] = int(std::floor((position[i] + t * dir[i] - lo_c[i]) * inv_res));
        if (u[i] < std::min(o[i], lt[i]) || u[i] > std::max(o[i], lt[i])) return false;
      }
      return (eff_all[std::size_t(u[0]) * sx + std::size_t(u[1]) * sy + std::size_t(u[2])] &
              kAll) != 0;
    };
    double t_lo = 0.0, t_hi = length;
    for (int it = 0; it < 3; ++it) {  // to 1/8 of the line: more probes cost more than they skip
      const double mid = 0.5 * (t_lo + t_hi);
      int u[3];
      if (freeBoxAt(mid, u)) {
        t_lo = mid;
        for (int i = 0; i < 3; ++i) box[i] = u[i];
      } else {
        t_hi = mid;
      }
    }
    const double t_skip = t_lo - res;
    if (t_skip > 0.0) {
      double tm[3] = {t_max[0], t_max[1], t_max[2]};
      int moved[3] = {0, 0, 0};
      bool inside = true;
      for (int i = 0; i < 3; ++i) {
        while (tm[i] < t_skip) {
          tm[i] += t_delta[i];
          ++moved[i];
        }
        const int at = o[i] + step[i] * moved[i];
        inside = inside && moved[i] <= left[i] && (at - o[i]) * (box[i] - at) >= 0;
      }
      if (inside) {
        for (int i = 0; i < 3; ++i) {
          t_max[i] = tm[i];
          left[i] -= moved[i];
        }
      }
    }
    std::ptrdiff_t cell = std::ptrdiff_t(lt[0] - step[0] * left[0]) * std::ptrdiff_t(sx) +
                          std::ptrdiff_t(lt[1] - step[1] * left[1]) * std::ptrdiff_t(sy) +
                          std::ptrdiff_t(lt[2] - step[2] * left[2]);
    const std::ptrdiff_t cs0 = step[0] * std::ptrdiff_t(sx), cs1 = step[1] * std::ptrdiff_t(sy),
                         cs2 = step[2];
    double t0 = t_max[0], t1 = t_max[1], t2 = t_max[2];
    const double d0 = t_delta[0], d1 = t_delta[1], d2 = t_delta[2];
    int left0 = left[0], left1 = left[1], left2 = left[2];
    ++st.rays;
    while (cell != std::ptrdiff_t(target_cell)) {
      if (occ_all[cell]) return false;
      const bool a01 = t0 < t1, a02 = t0 < t2, a12 = t1 < t2;
      const bool s0 = a01 & a02, s1 = !a01 & a12, s2 = !(s0 | s1);
      const double tm = s0 ? t0 : (s1 ? t1 : t2);
      if (!(tm < length)) return true;
      t0 = s0 ? t0 + d0 : t0;
      t1 = s1 ? t1 + d1 : t1;
      t2 = s2 ? t2 + d2 : t2;
      cell += s0 ? cs0 : (s1 ? cs1 : cs2);
      left0 -= s0;
      left1 -= s1;
      left2 -= s2;
      if ((left0 | left1 | left2) < 0) {
        --st.rays;
        return lineFree(centre, target);
      }
    }
    return true;
  };

  const bool by_hidden = visibility_.hidden > 0.0f, by_visible = visibility_.visible < 1.0f;
  const double soft_from2 = visibility_.soft_from >= 0.0
                                ? visibility_.soft_from * visibility_.soft_from
                                : std::numeric_limits<double>::infinity();
  const int brick_z0 = s.lo.k[2] >> kBrickShift;
  s.column_bricks.assign(std::size_t((hi.k[2] >> kBrickShift) - brick_z0 + 1), nullptr);

  for (int x : order[0]) {
    const int dx = std::abs(x - o[0]);
    const double rx2 = rel[0][std::size_t(x)] * rel[0][std::size_t(x)];
    if (rx2 > pass2) continue;
    for (int y : order[1]) {
      const int dy = std::abs(y - o[1]);
      const double rxy = rx2 + rel[1][std::size_t(y)] * rel[1][std::size_t(y)];
      if (rxy > pass2) continue;
      const std::size_t base = std::size_t(x) * sx + std::size_t(y) * sy;
      // The pass's z range in this column: outward from the origin's level while inside the ball.
      int zl = oz, zh = oz;
      if (!origin_inside) {  // no pass: every candidate gets a ray
        zl = 0;
        zh = s.nz - 1;
        while (zl <= zh && rxy + rz[zl] * rz[zl] > pass2) ++zl;
        while (zh >= zl && rxy + rz[zh] * rz[zh] > pass2) --zh;
        if (zl > zh) continue;
      } else {
        if (rxy + rz[oz] * rz[oz] > pass2) continue;
        while (zh + 1 < s.nz && rxy + rz[zh + 1] * rz[zh + 1] <= pass2) ++zh;
        while (zl > 0 && rxy + rz[zl - 1] * rz[zl - 1] <= pass2) --zl;
      }

      // Occupancy of the column from the bricks.
      const int kx = s.lo.k[0] + x, ky = s.lo.k[1] + y;
      std::uint8_t* occ = s.occupied.data() + base;
      for (int z = zl; z <= zh;) {
        const int kz = s.lo.k[2] + z;
        const int run = std::min(zh + 1 - z, kBrickSide - (kz & (kBrickSide - 1)));
        Brick* b = brickAt(kx, ky, kz);
        s.column_bricks[std::size_t((kz >> kBrickShift) - brick_z0)] = b;
        if (b) {
          const std::uint8_t* src = b->occupied.data() + brickIndex(kx, ky, kz);
          for (int r = 0; r < run; ++r) occ[z + r] = src[r * kBrickSide * kBrickSide];
        } else {
          for (int r = 0; r < run; ++r)
            occ[z + r] = occupiedKey(
                VoxelKey{{std::uint16_t(kx), std::uint16_t(ky), std::uint16_t(kz + r)}});
        }
        z += run;
      }

      // Dynamic programming step: the line to a voxel enters it from the neighbour one step closer
      // to the origin along some axis with a non-zero offset, weighted by how far the voxel lies
      // from the origin along that axis. An occupied neighbour passes on nothing.
      float* ef = s.eff_fraction.data() + base;
      std::uint8_t* efl = s.eff_flags.data() + base;
      const float* xf = s.neutral_fraction.data();
      const std::uint8_t* xfl = s.neutral_flags.data();
      const float* yf = xf;
      const std::uint8_t* yfl = xfl;
      if (dx) {
        const std::size_t b = x > o[0] ? base - sx : base + sx;
        xf = s.eff_fraction.data() + b;
        xfl = s.eff_flags.data() + b;
      }
      if (dy) {
        const std::size_t b = y > o[1] ? base - sy : base + sy;
        yf = s.eff_fraction.data() + b;
        yfl = s.eff_flags.data() + b;
      }
      const float wx = float(dx), wy = float(dy);
      float* own_f = s.own_fraction.data();
      std::uint8_t* own_fl = s.own_flags.data();
      if (!origin_inside) {
        for (int z = zl; z <= zh; ++z) {
          own_f[z] = 1.0f;
          own_fl[z] = kAny | kAll;
        }
      } else {
        // Upward from the origin's level (that voxel first), then downward from it.
        for (int dir = 0; dir < 2; ++dir) {
          float pf = dir ? ef[oz] : 0.0f;
          std::uint8_t pfl = dir ? efl[oz] : kAll;
          const int z_step = dir ? -1 : 1, z_end = dir ? zl - 1 : zh + 1;
          for (int z = dir ? oz - 1 : oz; z != z_end; z += z_step) {
            const int dz = dir ? oz - z : z - oz;
            const int sum = dx + dy + dz;
            float f;
            std::uint8_t fl;
            if (sum == 0) {
              f = 1.0f;
              fl = kAny | kAll;
            } else {
              // The term from the previous voxel of the column last: the pass along z waits on it.
              const float inv = s.inverse[std::size_t(sum)];
              f = (wx * xf[z] + wy * yf[z]) * inv + float(dz) * inv * pf;
              fl = std::uint8_t(((xfl[z] | yfl[z] | pfl) & kAny) | (xfl[z] & yfl[z] & pfl & kAll));
            }
            own_f[z] = f;
            own_fl[z] = fl;
            const bool o_z = occ[z] != 0;
            pf = o_z ? 0.0f : f;
            pfl = o_z ? std::uint8_t(0) : fl;
            ef[z] = pf;
            efl[z] = pfl;
          }
        }
      }

      // Candidates: in range and in the workspace.
      if (!in_ws[0][std::size_t(x)] || !in_ws[1][std::size_t(y)]) continue;
      int cl = zl, ch = zh;
      while (cl <= ch && !(rxy + rz[cl] * rz[cl] <= reach2 && zc[cl] >= workspace_.min[2])) ++cl;
      while (ch >= cl && !(rxy + rz[ch] * rz[ch] <= reach2 && zc[ch] <= workspace_.max[2])) --ch;
      if (cl > ch) continue;
      const bool soft = rxy >= soft_from2;
      for (int z = cl; z <= ch; ++z) st.cells += in_ws[2][std::size_t(z)];

      // Per view, the interval of candidates in its frustum.
      const double cxw = abs_centre[0][std::size_t(x)], cyw = abs_centre[1][std::size_t(y)];
      s.column_views.clear();
      auto exactAt = [&](const View& v, int z) {
        return v.frustum.contains(Vec3(cxw, cyw, zc[z]));
      };
      auto scan = [&](const View& v) {
        int a = cl;
        while (a <= ch && !exactAt(v, a)) ++a;
        if (a > ch) return;
        int b = ch;
        while (b > a && !exactAt(v, b)) --b;
        s.column_views.push_back({v.yaw, a, b});
      };
      std::uint64_t mask = all_views;
      if (gated && rxy >= kGateRadius * kGateRadius) {
        const double az = fastAtan2(rel[1][std::size_t(y)], rel[0][std::size_t(x)]);
        const int b = int((az + std::numbers::pi) * (kGateBins / (2.0 * std::numbers::pi)));
        mask = s.gate[std::size_t(std::clamp(b, 0, kGateBins - 1))];
      }
      for (std::size_t vi = 0; vi < s.views.size(); ++vi) {
        if (vi < 64 && !((mask >> vi) & 1u)) continue;
        const View& v = s.views[vi];
        if (!(v.range2 > 0.0)) continue;
        if (!v.level) {
          scan(v);
          continue;
        }
        const double wxv = cxw - v.ox, wyv = cyw - v.oy;
        const double h2 = wxv * wxv + wyv * wyv;
        if (h2 > v.range2 + 1e-6) continue;
        const double c_x = v.xx * wxv + v.xy * wyv, c_z = v.zx * wxv + v.zy * wyv;
        const double mag = (std::abs(c_x) + std::abs(c_z)) * (v.fx + v.cx + v.width) + 1e-12;
        if (c_z < -kSideEps * mag) continue;
        const double left = v.fx * c_x + v.cx * c_z, right = v.fx * c_x + (v.cx - v.width) * c_z;
        if (left < -kSideEps * mag || right > kSideEps * mag) continue;
        if (c_z <= kSideEps * mag || left <= kSideEps * mag || right >= -kSideEps * mag) {
          scan(v);  // on a side plane: the reference's test per voxel
          continue;
        }
        // Image rows: 0 <= fy * c_y / c_z + cy < height, c_y = a + yz * wz, yz < 0.
        const double a_y = v.yx * wxv + v.yy * wyv;
        const double hi_v = c_z * v.k_hi + a_y * v.k_a;
        const double lo_v = c_z * v.k_lo + a_y * v.k_a;
        // The range bounds wz by +-rr; when every candidate lies well inside (the usual case, the
        // range being larger than the workspace is tall) the bound selects the same candidates
        // whether applied or not, and the square root is skipped.
        const double dz_max =
            std::max(std::abs(zc[cl] - v.oz), std::abs(zc[ch] - v.oz)) + 2.0 * kBoundEps;
        double lo_w = lo_v, hi_w = hi_v;
        if (h2 + dz_max * dz_max >= v.range2) {
          const double rr = std::sqrt(std::max(0.0, v.range2 - h2));
          lo_w = std::max(lo_v, -rr);
          hi_w = std::min(hi_v, rr);
        }
        if (lo_w > hi_w + kBoundEps) continue;
        // First and last candidate with lo_w < wz <= hi_w, boundary centres by the exact test.
        int a = std::clamp(int(std::ceil((lo_w + v.oz - zc[0]) * inv_res)) - 1, cl, ch + 1);
        while (a <= ch && zc[a] - v.oz <= lo_w - kBoundEps) ++a;
        while (a > cl && zc[a - 1] - v.oz > lo_w - kBoundEps) --a;
        int b = std::clamp(int(std::floor((hi_w + v.oz - zc[0]) * inv_res)) + 1, cl - 1, ch);
        while (b >= cl && zc[b] - v.oz > hi_w + kBoundEps) --b;
        while (b < ch && zc[b + 1] - v.oz <= hi_w + kBoundEps) ++b;
        while (a <= b && zc[a] - v.oz <= lo_w + kBoundEps && !exactAt(v, a)) ++a;
        while (b >= a && zc[b] - v.oz >= hi_w - kBoundEps && !exactAt(v, b)) --b;
        if (a <= b) s.column_views.push_back({v.yaw, a, b});
      }
      if (s.column_views.empty()) continue;

      // Per yaw, the union of its cameras' intervals (views come in yaw order).
      Scratch::Column column{base, x, y, std::uint32_t(s.intervals.size()), 0};
      for (std::size_t i = 0; i < s.column_views.size();) {
        std::size_t j = i;
        while (j < s.column_views.size() && s.column_views[j].yaw == s.column_views[i].yaw) ++j;
        std::sort(s.column_views.begin() + std::ptrdiff_t(i),
                  s.column_views.begin() + std::ptrdiff_t(j),
                  [](const Interval& p, const Interval& q) { return p.k0 < q.k0; });
        Interval cur = s.column_views[i];
        for (std::size_t k = i + 1; k < j; ++k) {
          const Interval& next = s.column_views[k];
          if (next.k0 <= cur.k1 + 1) {
            cur.k1 = std::max(cur.k1, next.k1);
          } else {
            s.intervals.push_back(cur);
            cur = next;
          }
        }
        s.intervals.push_back(cur);
        i = j;
      }
      column.iv1 = std::uint32_t(s.intervals.size());
      s.columns.push_back(column);

      // Visibility of the voxels some yaw sees; their values, or NaN while not valued.
      std::uint8_t* need = s.need.data();
      const Interval* ivs = s.intervals.data();
      for (std::uint32_t i = column.iv0; i < column.iv1; ++i)
        std::fill(need + ivs[i].k0, need + ivs[i].k1 + 1, std::uint8_t(1));
      float* vis_value = s.vis_value.data() + base;
      std::uint8_t* vis = s.vis.data() + base;
      for (int z = cl; z <= ch; ++z) {
        if (!need[z]) continue;
        need[z] = 0;
        vis_value[z] = 0.0f;
        vis[z] = 0;
        if (!in_ws[2][std::size_t(z)]) continue;
        const int kz = s.lo.k[2] + z;
        Brick* b = s.column_bricks[std::size_t((kz >> kBrickShift) - brick_z0)];
        float* slot = b ? &b->value[std::size_t(brickIndex(kx, ky, kz))] : nullptr;
        const float value = slot ? *slot : std::numeric_limits<float>::quiet_NaN();
        if (skip_zero && value == 0.0f) continue;  // known to add nothing
        ++st.in_view;
        const std::uint8_t fl = own_fl[z];
        bool visible;
        float weight = s.weight;
        if (!origin_inside) {
          visible = false;  // decided by a ray below
        } else if (!(fl & kAny)) {
          continue;  // every path blocked: the line is too
        } else if (fl & kAll) {
          visible = true;
        } else {
          const float f = own_f[z];
          if (by_hidden && f <= visibility_.hidden) continue;
          visible = by_visible && f >= visibility_.visible;
          if (!visible && soft) {  // counted by its share of free paths instead of a ray
            weight *= f;
            visible = true;
          }
        }
        const VoxelKey key{{std::uint16_t(kx), std::uint16_t(ky), std::uint16_t(kz)}};
        if (!visible &&
            !(origin_inside ? lineFreeLocal(Vec3(cxw, cyw, zc[z]), key, base + std::size_t(z))
                            : lineFree(Vec3(cxw, cyw, zc[z]), key)))
          continue;
        ++st.visible;
        vis[z] = 1;
        if (std::isnan(value)) {
          vis_value[z] = value;
          s.pending.push_back(base + std::size_t(z));
          s.pending_key.push_back(key);
          s.pending_slot.push_back(slot);
          s.pending_weight.push_back(weight);
        } else {
          vis_value[z] = value * weight;
        }
      }
    }
  }
}

void GridViewGain::valuePending(Scratch& s) const {
  if (s.pending.empty()) return;
  const std::size_t n_p = s.pending.size();
  s.inputs.clear();
  for (const VoxelKey& key : s.pending_key) s.inputs.add(map_, gain_, key, map_.state(key));
  s.inputs.evaluate(map_, gain_, s.out);
  for (std::size_t j = 0; j < n_p; ++j) {
    s.vis_value[s.pending[j]] = s.out[j] * s.pending_weight[j];
    if (s.pending_slot[j]) *s.pending_slot[j] = s.out[j];
  }
  stats().valued += n_p;
}

void GridViewGain::evaluate(const Vec3& position, std::span<const double> yaws,
                            std::span<double> gains, const ViewGainOptions& options) const {
  if (yaws.size() != gains.size())
    throw std::invalid_argument("GridViewGain::evaluate: " + std::to_string(yaws.size()) +
                                " yaws but " + std::to_string(gains.size()) + " gain slots");
  thread_local Scratch s;
  std::fill(gains.begin(), gains.end(), 0.0);
  for (std::size_t start = 0; start < yaws.size(); start += 64) {
    const std::size_t n_yaws = std::min<std::size_t>(64, yaws.size() - start);
    collect(position, yaws.subspan(start, n_yaws), options, true, s);
    valuePending(s);
    // Per column and yaw, the sum over the union of its cameras' intervals, in a fixed order that
    // depends on nothing but that yaw: a yaw gets the same gain alone or in any batch.
    for (const Scratch::Column& c : s.columns) {
      const float* v = s.vis_value.data() + c.base;
      int k0 = std::numeric_limits<int>::max(), k1 = -1;
      for (std::uint32_t i = c.iv0; i < c.iv1; ++i) {
        k0 = std::min(k0, s.intervals[i].k0);
        k1 = std::max(k1, s.intervals[i].k1);
      }
      // prefix[z - k0] = sum of the values below z: float values summed in double, exact unless
      // their magnitudes span more than about 29 bits.
      double* prefix = s.prefix.data();
      prefix[0] = 0.0;
      for (int z = k0; z <= k1; ++z) prefix[z - k0 + 1] = prefix[z - k0] + double(v[z]);
      for (std::uint32_t i = c.iv0; i < c.iv1; ++i) {
        const Interval& iv = s.intervals[i];
        gains[start + iv.yaw] += prefix[iv.k1 - k0 + 1] - prefix[iv.k0 - k0];
      }
    }
  }
}

void GridViewGain::visibleVoxels(const Vec3& position, double yaw, const ViewGainOptions& options,
                                 std::vector<VoxelKey>& out) const {
  Scratch s;
  const double yaws[1] = {yaw};
  collect(position, yaws, options, false, s);
  out.clear();
  for (const Scratch::Column& c : s.columns)
    for (std::uint32_t i = c.iv0; i < c.iv1; ++i)
      for (int z = s.intervals[i].k0; z <= s.intervals[i].k1; ++z)
        if (s.vis[c.base + std::size_t(z)])
          out.push_back(VoxelKey{{std::uint16_t(s.lo.k[0] + c.x), std::uint16_t(s.lo.k[1] + c.y),
                                  std::uint16_t(s.lo.k[2] + z)}});
  std::sort(out.begin(), out.end(),
            [](const VoxelKey& a, const VoxelKey& b) { return a.packed() < b.packed(); });
}

}  // namespace nbv
