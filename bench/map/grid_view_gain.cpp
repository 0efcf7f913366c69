#include "map/grid_view_gain.h"

#include <algorithm>
#include <array>
#include <atomic>
#include <bit>
#include <cmath>
#include <limits>
#include <memory>
#include <mutex>
#include <numbers>
#include <stdexcept>
#include <string>

#include "map/gain_batch.h"
#include "map/voxel_walk.h"

namespace nbv {
namespace {

constexpr int kBrickShift = 3;
constexpr int kBrickSide = 1 << kBrickShift;
constexpr int kBrickVoxels = kBrickSide * kBrickSide * kBrickSide;
// Bricks kept per thread before the cache starts afresh (about 5 KB each).
constexpr std::size_t kMaxBricks = 1u << 14;
// Largest brick table (one int32 per brick of the workspace); bigger workspaces are not cached.
constexpr std::size_t kMaxTable = 1u << 24;

constexpr std::uint8_t kAny = 1;  // some monotone lattice path from the origin is free
constexpr std::uint8_t kAll = 2;  // every one is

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
  std::size_t filled = 0;  // bricks read from the map, for stats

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

// atan2 within 1e-5 rad (a minimax polynomial on [0, 1] and octant symmetry); the view table's
// margin covers the error.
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

// Per thread: for the last yaw set evaluated with one view table, per table bin the yaws whose
// cameras surely see the bin's directions (`sure`) and those that need the per-yaw test (`maybe`),
// range aside. Planners call with the same quantized yaw set again and again.
struct YawTable {
  std::shared_ptr<const void> table;  // held, so its address cannot be reused while cached
  std::vector<double> yaws;
  std::vector<std::uint64_t> sure, maybe;
};

YawTable& yawTable() {
  thread_local YawTable t;
  return t;
}

}  // namespace

// Directions from the body binned by azimuth (uniform) and sine of elevation, per band of distance
// from the body: per camera, whether every direction of the bin lies inside its field of view
// (sure) or some may (border), with the margin the camera's offset from the body needs from the
// band's nearest distance on: a point at distance d is seen from the camera at most
// asin(offset / d) away from its direction from the body. Voxels nearer than the first band, and
// border bins, get the exact frustum test; the table only saves tests whose answer it knows.
struct GridViewGain::ViewTable {
  static constexpr int kAz = 360;  // 1 degree; quantized yaw sets of 4, 6, 8, 12 ... shift exactly
  static constexpr int kEl = 128;
  static constexpr int kBands = 3;
  static constexpr double kBandStart[kBands] = {1.5, 3.0, 6.0};
  static constexpr int kMaxCameras = 16;
  std::vector<std::uint16_t> sure, border;  // [band][azimuth][elevation], camera bits

  static std::size_t at(int band, int az, int el) {
    return (std::size_t(band) * kAz + std::size_t(az)) * kEl + std::size_t(el);
  }
  static int band(double distance) { return distance < 3.0 ? 0 : distance < 6.0 ? 1 : 2; }

  explicit ViewTable(const Rig& rig) {
    const std::size_t n = std::size_t(kBands) * kAz * kEl;
    sure.assign(n, 0);
    border.assign(n, 0);
    const double d_az = 2.0 * std::numbers::pi / kAz;
    for (std::size_t c = 0; c < rig.cameras.size(); ++c) {
      const Camera& camera = rig.cameras[c];
      const CameraIntrinsics& k = camera.intrinsics;
      // Inward normals of the four planes through the camera centre and the image edges (pixel
      // edges 0 and width, 0 and height), in the body frame: n . direction >= 0 inside.
      const Eigen::Matrix3d r = camera.body_T_camera.linear();
      const Vec3 planes[4] = {(r * Vec3(k.fx, 0, k.cx)).normalized(),
                              (r * Vec3(-k.fx, 0, k.width - k.cx)).normalized(),
                              (r * Vec3(0, k.fy, k.cy)).normalized(),
                              (r * Vec3(0, -k.fy, k.height - k.cy)).normalized()};
      const double offset = camera.body_T_camera.translation().norm();
      const std::uint16_t bit = std::uint16_t(1u << c);
      for (int b = 0; b < kBands; ++b) {
        const double margin = std::asin(std::min(1.0, offset / kBandStart[b])) + 1e-3;
        for (int e = 0; e < kEl; ++e) {
          const double s0 = -1.0 + 2.0 * e / kEl, s1 = -1.0 + 2.0 * (e + 1) / kEl;
          const double el0 = std::asin(std::clamp(s0, -1.0, 1.0)),
                       el1 = std::asin(std::clamp(s1, -1.0, 1.0));
          const double el = 0.5 * (el0 + el1);
          const double cos_max =
              (el0 <= 0.0 && el1 >= 0.0) ? 1.0 : std::max(std::cos(el0), std::cos(el1));
          // Angular radius of the bin around its centre direction, plus the margin.
          const double radius = 0.5 * (el1 - el0) + 0.5 * d_az * cos_max + margin;
          const double t = radius >= 0.5 * std::numbers::pi ? 2.0 : std::sin(radius);
          for (int a = 0; a < kAz; ++a) {
            const double az = -std::numbers::pi + (a + 0.5) * d_az;
            const Vec3 d(std::cos(el) * std::cos(az), std::cos(el) * std::sin(az), std::sin(el));
            bool inside = true, outside = false;
            for (const Vec3& p : planes) {
              const double dot = p.dot(d);
              inside = inside && dot >= t;
              outside = outside || dot <= -t;
            }
            if (inside)
              sure[at(b, a, e)] |= bit;
            else if (!outside)
              border[at(b, a, e)] |= bit;
          }
        }
      }
    }
  }
};

struct GridViewGain::Scratch {
  int nx = 0, ny = 0, nz = 0;
  VoxelKey lo;
  std::vector<std::uint8_t> occupied;  // per local cell
  std::vector<std::uint8_t> flags;     // kAny | kAll
  std::vector<float> fraction;         // share of free monotone paths
  std::vector<VoxelKey> keys;          // voxels visible for some yaw
  std::vector<std::uint64_t> masks;    // the yaws (bits) that see them
  std::vector<float> values;           // and their gain values
  std::vector<float*> vis_slot;        // and where those are cached (null: not cached)
  // Candidates: voxels in range and workspace not surely hidden, by local coordinates.
  std::vector<std::array<std::uint16_t, 3>> cand_xyz;
  std::vector<std::uint8_t> cand_sure;  // surely visible (no ray needed)
  std::vector<VoxelKey> cand_key;
  std::vector<float*> cand_slot;  // cached gain value (null: not cached)
  std::vector<float> cand_value;
  std::vector<float> p, probs, out;
  std::vector<std::uint8_t> observed;
  std::vector<std::size_t> pending;
  std::vector<float> inverse;  // 1 / n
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
  bool pinholes = rig.cameras.size() <= std::size_t(ViewTable::kMaxCameras);
  for (const Camera& c : rig.cameras)
    pinholes = pinholes && c.intrinsics.fx > 0.0 && c.intrinsics.fy > 0.0 &&
               c.intrinsics.width > 0 && c.intrinsics.height > 0;
  if (pinholes) table_ = sharedViewTable(rig);
}

// Evaluators of the same rig share one table (building it takes milliseconds).
std::shared_ptr<const GridViewGain::ViewTable> GridViewGain::sharedViewTable(const Rig& rig) {
  std::vector<double> signature;
  for (const Camera& c : rig.cameras) {
    const CameraIntrinsics& k = c.intrinsics;
    signature.insert(signature.end(), {k.fx, k.fy, k.cx, k.cy, double(k.width), double(k.height)});
    signature.insert(signature.end(), c.body_T_camera.matrix().data(),
                     c.body_T_camera.matrix().data() + 16);
  }
  static std::mutex mutex;
  static std::vector<std::pair<std::vector<double>, std::shared_ptr<const ViewTable>>> tables;
  std::lock_guard<std::mutex> lock(mutex);
  for (const auto& [sig, table] : tables)
    if (sig == signature) return table;
  if (tables.size() >= 16) tables.erase(tables.begin());
  tables.emplace_back(signature, std::make_shared<const ViewTable>(rig));
  return tables.back().second;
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
  s.keys.clear();
  s.masks.clear();
  s.values.clear();
  s.vis_slot.clear();
  s.cand_xyz.clear();
  s.cand_sure.clear();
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
      for (int v = 0; v < kBrickVoxels; ++v) {
        const VoxelKey k{{std::uint16_t(x0 + (v & 7)), std::uint16_t(y0 + ((v >> 3) & 7)),
                          std::uint16_t(z0 + (v >> 6))}};
        brick.occupied[std::size_t(v)] = map_.state(k).occupancy == Occupancy::kOccupied;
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
    return map_.state(k).occupancy == Occupancy::kOccupied;
  };

  // Per (yaw, camera): the frustum, its optical axis and a cone around it for a cheap reject.
  const std::size_t n_cams = rig_.cameras.size();
  std::vector<walk::Frustum> frusta;
  std::vector<Vec3> axes;
  std::vector<double> cones;
  // Cos of the widest angle between a camera's optical axis and a frustum corner, loosened for
  // points seen from the body position instead of the camera (the cone is used beyond 1 m only).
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
      // A camera with no range keeps its slot and sees nothing.
      frusta.emplace_back(world_T_camera, camera.intrinsics, range);
      axes.push_back(world_T_camera.linear().col(2));
      reach = std::max(reach, range + (world_T_camera.translation() - position).norm());
    }
  }
  if (!(reach > 0.0) || yaws.empty()) return;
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
  s.occupied.resize(cells);
  s.flags.resize(cells);
  s.fraction.resize(cells);
  for (int x = 0; x < s.nx; ++x)
    for (int y = 0; y < s.ny; ++y) {
      const int kx = s.lo.k[0] + x, ky = s.lo.k[1] + y;
      std::uint8_t* row = s.occupied.data() + (std::size_t(x) * s.ny + y) * s.nz;
      for (int z = 0; z < s.nz;) {
        const int kz = s.lo.k[2] + z;
        const int run = std::min(s.nz - z, kBrickSide - (kz & (kBrickSide - 1)));
        if (Brick* b = brickAt(kx, ky, kz)) {
          for (int r = 0; r < run; ++r)
            row[z + r] = b->occupied[std::size_t(brickIndex(kx, ky, kz + r))];
        } else {
          for (int r = 0; r < run; ++r)
            row[z + r] = occupiedKey(
                VoxelKey{{std::uint16_t(kx), std::uint16_t(ky), std::uint16_t(kz + r)}});
        }
        z += run;
      }
    }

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
  const int total = n[0] + n[1] + n[2];
  if (int(s.inverse.size()) < total + 1) {
    s.inverse.resize(std::size_t(total) + 1);
    for (int i = 1; i <= total; ++i) s.inverse[std::size_t(i)] = 1.0f / float(i);
  }
  const double reach2 = reach * reach;
  const std::size_t sx = std::size_t(s.ny) * s.nz, sy = std::size_t(s.nz);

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

  // Per yaw: the view table's azimuth shift (whole bins, or between two bins), per camera: the
  // distances within which a voxel is surely in range, beyond which surely not.
  const ViewTable* table = rig_.cameras.size() <= 32 ? table_.get() : nullptr;
  const double az_scale = ViewTable::kAz / (2.0 * std::numbers::pi);
  std::vector<int> shift(yaws.size());
  std::vector<std::uint8_t> split(yaws.size());
  for (std::size_t q = 0; q < yaws.size(); ++q) {
    const double t = -yaws[q] * az_scale;
    const double whole = std::round(t);
    split[q] = std::abs(t - whole) > 1e-6;
    int k = split[q] ? int(std::floor(t)) : int(whole);
    k %= ViewTable::kAz;
    shift[q] = k < 0 ? k + ViewTable::kAz : k;
  }
  std::vector<double> range_sure(n_cams), range_out(n_cams);
  for (std::size_t c = 0; c < n_cams; ++c) {
    const double range = rangeFor(rig_.cameras[c], options);
    const double offset = rig_.cameras[c].body_T_camera.translation().norm();
    range_sure[c] = range - offset;
    range_out[c] = range + offset;
  }
  // The exact frustum test of the reference for yaw q and the cameras in `cams`, with the cone
  // around the optical axis as a cheap reject first.
  Vec3 centre, w;
  double w_norm = 0.0;
  auto exact = [&](std::size_t q, std::uint32_t cams) {
    for (; cams; cams &= cams - 1) {
      const std::size_t c = std::size_t(std::countr_zero(cams));
      const std::size_t pc = q * n_cams + c;
      if (w_norm > 1.0 && w.dot(axes[pc]) < cones[c] * w_norm) continue;
      if (frusta[pc].contains(centre)) return true;
    }
    return false;
  };

  const bool by_hidden = visibility_.hidden > 0.0f, by_visible = visibility_.visible < 1.0f;
  for (int x : order[0]) {
    const int dx = std::abs(x - o[0]);
    const std::ptrdiff_t px = x > o[0] ? -std::ptrdiff_t(sx) : std::ptrdiff_t(sx);
    for (int y : order[1]) {
      const int dy = std::abs(y - o[1]);
      const std::ptrdiff_t py = y > o[1] ? -std::ptrdiff_t(sy) : std::ptrdiff_t(sy);
      const std::size_t row = std::size_t(x) * sx + std::size_t(y) * sy;
      const double rxy = rel[0][std::size_t(x)] * rel[0][std::size_t(x)] +
                         rel[1][std::size_t(y)] * rel[1][std::size_t(y)];
      const bool ws_xy = in_ws[0][std::size_t(x)] && in_ws[1][std::size_t(y)];
      for (int z : order[2]) {
        const int dz = std::abs(z - o[2]);
        const std::size_t i = row + std::size_t(z);
        // Dynamic programming step: the line to this voxel enters it from the neighbour one step
        // closer to the origin along some axis with a non-zero offset.
        const int sum = dx + dy + dz;
        if (sum == 0 || !origin_inside) {
          s.flags[i] = kAny | kAll;
          s.fraction[i] = 1.0f;
        } else {
          float f = 0.0f;
          std::uint8_t any = 0, all = kAll;
          // The neighbour one step back toward the viewpoint along an axis, weighted by how far
          // the voxel lies from the viewpoint along that axis.
          const auto from = [&](int weight, std::size_t j) {
            if (s.occupied[j]) {
              all = 0;
              return;
            }
            f += float(weight) * s.fraction[j];
            any |= s.flags[j];
            all &= s.flags[j];
          };
          if (dx) from(dx, std::size_t(std::ptrdiff_t(i) + px));
          if (dy) from(dy, std::size_t(std::ptrdiff_t(i) + py));
          if (dz) from(dz, z > o[2] ? i - 1 : i + 1);
          s.fraction[i] = f * s.inverse[std::size_t(sum)];
          s.flags[i] = std::uint8_t((any & kAny) | (all & kAll));
        }

        // Candidates: in range, in the workspace and not surely hidden.
        if (!ws_xy || !in_ws[2][std::size_t(z)]) continue;
        const double rz = rel[2][std::size_t(z)];
        if (rxy + rz * rz > reach2) continue;
        ++st.cells;
        const std::uint8_t fl = s.flags[i];
        std::uint8_t sure = 0;
        if (origin_inside) {
          if (!(fl & kAny)) continue;  // every path blocked: the line is too
          const float f = s.fraction[i];
          if (!(fl & kAll) && by_hidden && f <= visibility_.hidden) continue;
          sure = (fl & kAll) || (by_visible && f >= visibility_.visible);
        }
        s.cand_xyz.push_back({std::uint16_t(x), std::uint16_t(y), std::uint16_t(z)});
        s.cand_sure.push_back(sure);
      }
    }
  }

  // Keys and cached gain values of the candidates (NaN: not valued yet at this map revision).
  const std::size_t n_cand = s.cand_xyz.size();
  s.cand_key.resize(n_cand);
  s.cand_slot.resize(n_cand);
  s.cand_value.resize(n_cand);
  for (std::size_t c = 0; c < n_cand; ++c) {
    const auto& l = s.cand_xyz[c];
    const VoxelKey key{{std::uint16_t(s.lo.k[0] + l[0]), std::uint16_t(s.lo.k[1] + l[1]),
                        std::uint16_t(s.lo.k[2] + l[2])}};
    s.cand_key[c] = key;
    Brick* b = brickAt(key.k[0], key.k[1], key.k[2]);
    float* slot = b ? &b->value[std::size_t(brickIndex(key.k[0], key.k[1], key.k[2]))] : nullptr;
    s.cand_slot[c] = slot;
    s.cand_value[c] = slot ? *slot : std::numeric_limits<float>::quiet_NaN();
  }

  // The yaw table for this yaw set, (re)built when the set changes.
  const std::uint64_t all_yaws =
      yaws.size() >= 64 ? ~std::uint64_t(0) : (std::uint64_t(1) << yaws.size()) - 1;
  const YawTable* yaw_table = nullptr;
  if (table && yaws.size() >= 4) {
    YawTable& t = yawTable();
    if (t.table.get() != table ||
        !std::equal(t.yaws.begin(), t.yaws.end(), yaws.begin(), yaws.end())) {
      t.table = table_;
      t.yaws.assign(yaws.begin(), yaws.end());
      t.sure.assign(table->sure.size(), 0);
      t.maybe.assign(table->sure.size(), 0);
      for (int b = 0; b < ViewTable::kBands; ++b)
        for (int az = 0; az < ViewTable::kAz; ++az)
          for (int el = 0; el < ViewTable::kEl; ++el) {
            const std::size_t row = ViewTable::at(b, 0, el);
            const std::size_t bin = ViewTable::at(b, az, el);
            for (std::size_t q = 0; q < yaws.size(); ++q) {
              int j = az + shift[q];
              if (j >= ViewTable::kAz) j -= ViewTable::kAz;
              std::uint32_t in = table->sure[row + std::size_t(j) * ViewTable::kEl];
              std::uint32_t maybe = table->border[row + std::size_t(j) * ViewTable::kEl];
              if (split[q]) {
                const std::size_t j1 = std::size_t(j + 1 == ViewTable::kAz ? 0 : j + 1);
                const std::uint32_t in1 = table->sure[row + j1 * ViewTable::kEl];
                maybe = (maybe | table->border[row + j1 * ViewTable::kEl] | in | in1) & ~(in & in1);
                in &= in1;
              }
              if (in)
                t.sure[bin] |= std::uint64_t(1) << q;
              else if (maybe)
                t.maybe[bin] |= std::uint64_t(1) << q;
            }
          }
    }
    yaw_table = &t;
  }

  const float weight = float(visibility_.stride * visibility_.stride * visibility_.stride);
  // Which yaws see each candidate worth something, and is it visible?
  for (std::size_t c = 0; c < n_cand; ++c) {
    if (skip_zero && s.cand_value[c] == 0.0f) continue;  // known to add nothing
    const auto& l = s.cand_xyz[c];
    w = Vec3(rel[0][l[0]], rel[1][l[1]], rel[2][l[2]]);
    centre = Vec3(abs_centre[0][l[0]], abs_centre[1][l[1]], abs_centre[2][l[2]]);
    w_norm = w.norm();
    std::uint64_t mask = 0;
    if (table && w_norm >= ViewTable::kBandStart[0]) {
      const int az = std::min(ViewTable::kAz - 1,
                              int((fastAtan2(w.y(), w.x()) + std::numbers::pi) * az_scale));
      const int el =
          std::clamp(int((w.z() / w_norm + 1.0) * (0.5 * ViewTable::kEl)), 0, ViewTable::kEl - 1);
      std::uint32_t out = 0, range_border = 0;
      for (std::size_t k = 0; k < n_cams; ++k) {
        if (w_norm > range_out[k])
          out |= 1u << k;
        else if (w_norm > range_sure[k])
          range_border |= 1u << k;
      }
      const std::size_t row = ViewTable::at(ViewTable::band(w_norm), 0, el);
      const std::uint16_t* sure_row = table->sure.data() + row;
      const std::uint16_t* border_row = table->border.data() + row;
      std::uint64_t todo = all_yaws;
      if (yaw_table && !(out | range_border)) {
        const std::size_t bin = row + std::size_t(az) * ViewTable::kEl;
        mask = yaw_table->sure[bin];
        todo = yaw_table->maybe[bin];
      }
      for (; todo; todo &= todo - 1) {
        const std::size_t q = std::size_t(std::countr_zero(todo));
        int j = az + shift[q];
        if (j >= ViewTable::kAz) j -= ViewTable::kAz;
        std::uint32_t in = sure_row[std::size_t(j) * ViewTable::kEl];
        std::uint32_t maybe = border_row[std::size_t(j) * ViewTable::kEl];
        if (split[q]) {
          const std::size_t j1 = std::size_t(j + 1 == ViewTable::kAz ? 0 : j + 1);
          const std::uint32_t in1 = sure_row[j1 * ViewTable::kEl];
          maybe = (maybe | border_row[j1 * ViewTable::kEl] | in | in1) & ~(in & in1);
          in &= in1;
        }
        // Directions surely in view whose range alone is in doubt need only the range test.
        std::uint32_t range_only = in & range_border & ~out;
        maybe &= ~out;
        in &= ~(out | range_border);
        bool seen = in != 0;
        for (; !seen && range_only; range_only &= range_only - 1) {
          const std::size_t pc = q * n_cams + std::size_t(std::countr_zero(range_only));
          seen = (centre - frusta[pc].origin).squaredNorm() <= frusta[pc].range2;
        }
        if (seen || exact(q, maybe)) mask |= std::uint64_t(1) << q;
      }
    } else {
      const std::uint32_t all = n_cams >= 32 ? ~0u : (1u << n_cams) - 1u;
      for (std::size_t q = 0; q < yaws.size(); ++q)
        if (exact(q, all)) mask |= std::uint64_t(1) << q;
    }
    if (!mask) continue;
    ++st.in_view;
    if (!s.cand_sure[c] && !lineFree(centre, s.cand_key[c])) continue;
    s.keys.push_back(s.cand_key[c]);
    s.masks.push_back(mask);
    s.values.push_back(s.cand_value[c]);
    s.vis_slot.push_back(s.cand_slot[c]);
  }
  st.visible = s.keys.size();

  // Values of the visible voxels not valued yet, in one batch, then cached.
  s.pending.clear();
  for (std::size_t i = 0; i < s.keys.size(); ++i)
    if (std::isnan(s.values[i])) s.pending.push_back(i);
  if (!s.pending.empty()) {
    const bool semantics = gain_.needsClassProbabilities();
    const std::size_t k_n = std::size_t(map_.numClasses());
    const std::size_t n_p = s.pending.size();
    s.p.resize(n_p);
    s.observed.resize(n_p);
    s.probs.resize(semantics ? n_p * k_n : 0);
    for (std::size_t j = 0; j < n_p; ++j) {
      const VoxelKey& key = s.keys[s.pending[j]];
      const VoxelState vs = map_.state(key);
      s.p[j] = vs.p_occupied;
      s.observed[j] = vs.observed ? 1 : 0;
      if (semantics) map_.classProbabilities(key, std::span<float>(s.probs.data() + j * k_n, k_n));
    }
    evaluateGain(gain_, s.p, s.observed, semantics ? s.probs.data() : nullptr, int(k_n), res,
                 s.out);
    for (std::size_t j = 0; j < n_p; ++j) {
      const std::size_t i = s.pending[j];
      s.values[i] = s.out[j];
      if (s.vis_slot[i]) *s.vis_slot[i] = s.out[j];
    }
    st.valued += n_p;
  }
  if (weight != 1.0f)
    for (float& v : s.values) v *= weight;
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
    for (std::size_t i = 0; i < s.keys.size(); ++i) {
      const double v = s.values[i];
      for (std::uint64_t m = s.masks[i]; m; m &= m - 1)
        gains[start + std::size_t(std::countr_zero(m))] += v;
    }
  }
}

void GridViewGain::visibleVoxels(const Vec3& position, double yaw, const ViewGainOptions& options,
                                 std::vector<VoxelKey>& out) const {
  Scratch s;
  const double yaws[1] = {yaw};
  collect(position, yaws, options, false, s);
  out = s.keys;
  std::sort(out.begin(), out.end(),
            [](const VoxelKey& a, const VoxelKey& b) { return a.packed() < b.packed(); });
}

}  // namespace nbv
