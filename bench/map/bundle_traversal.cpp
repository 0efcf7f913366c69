#include "map/bundle_traversal.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <atomic>
#include <bit>
#include <chrono>
#include <cmath>
#include <limits>

#include "map/ray_keys.h"
#include "map/ray_times.h"

namespace nbv {

namespace {

// Direction tiles per octant side in gnomonic coordinates (|d_y|, |d_z|) / (|d_x| + |d_y| + |d_z|):
// 1/50 is ~6 pixels of a 512-pixel-wide camera, so a tile's rays make a tube a voxel or two wide.
constexpr int kTiles = 50;
constexpr std::uint32_t kNoTile = ~std::uint32_t(0);
constexpr std::uint32_t kFragile = kNoTile - 1;
constexpr std::size_t kMaxBundle = 512;
// Bounds of the members' values: times grow with t0 and td, so the smallest t0 and td give a lower
// bound of every member's T_i(k) and the largest an upper bound; stored pre-scaled (kShrink,
// kGrow) so a bound is one multiply-add.
struct Node {
  double t0_lo[3], td_lo[3], t0_hi[3], td_hi[3];
  double length_lo, length_hi;
  bool empty;
};

int decideNode(const Node& b, const int n[3]) {
  double el[3], eh[3], xl[3], xh[3];
  for (int a = 0; a < 3; ++a) xl[a] = timeAt(b.t0_lo[a], b.td_lo[a], n[a]);
  // Most rejected candidates lie beyond every member's end: settle them before the entry times.
  if (std::min(std::min(xl[0], xl[1]), xl[2]) > b.length_hi) return 0;
  for (int a = 0; a < 3; ++a) {
    if (n[a] == 0) {
      el[a] = eh[a] = -kInfinity;
    } else {
      el[a] = timeAt(b.t0_lo[a], b.td_lo[a], n[a] - 1);
      eh[a] = timeAt(b.t0_hi[a], b.td_hi[a], n[a] - 1);
    }
    xh[a] = timeAt(b.t0_hi[a], b.td_hi[a], n[a]);
  }
  return decideBounds(el, eh, xl, xh, b.length_lo, b.length_hi);
}

struct Walker {
  // Per thread, kept across scans: a stamp per grid voxel (the bundle that last queued it).
  std::vector<std::uint32_t> stamp;
  std::uint32_t bundle_id = 0;
  std::vector<Node> nodes;
  struct State {
    std::int16_t n[3];
    std::uint32_t witness;
  };
  std::vector<State> layer, next;
  std::size_t tests = 0, exact = 0;

  const RayTimes* const* rays = nullptr;
  std::size_t count = 0, leaves = 0;

  static constexpr std::uint32_t kNone = ~std::uint32_t(0);

  // A member ray (its leaf index) that visits state n, or kNone when no member of node v does.
  std::uint32_t search(std::size_t v, const int n[3]) {
    const Node& b = nodes[v];
    if (b.empty) return kNone;
    ++tests;
    const int d = decideNode(b, n);
    if (d == 0) return kNone;
    if (d == 1) return firstLeaf(v);
    if (v >= leaves) {
      ++exact;
      return exactVisit(*rays[v - leaves], n) ? std::uint32_t(v - leaves) : kNone;
    }
    const std::uint32_t w = search(2 * v, n);
    return w != kNone ? w : search(2 * v + 1, n);
  }
  std::uint32_t firstLeaf(std::size_t v) const {
    while (v < leaves) v *= 2;  // the left-most leaf; it is never padding
    return std::uint32_t(v - leaves);
  }
  // Settled by the bundle's bounds when it can be; else the ray that visited the previous state,
  // which usually visits one of its successors; else the halves.
  std::uint32_t witness(std::uint32_t hint, const int n[3]) {
    ++tests;
    int d = decideNode(nodes[1], n);
    if (d == 0) return kNone;
    if (d == 1) return hint;
    if (leaves == 1) {
      ++exact;
      return exactVisit(*rays[0], n) ? 0 : kNone;
    }
    ++tests;
    d = decideNode(nodes[leaves + hint], n);
    if (d == 1 || (d < 0 && exactVisit(*rays[hint], n))) return hint;
    const std::uint32_t w = search(2, n);
    return w != kNone ? w : search(3, n);
  }

  void build(const RayTimes* const* bundle, std::size_t size) {
    rays = bundle;
    count = size;
    leaves = 1;
    while (leaves < count) leaves *= 2;
    nodes.resize(2 * leaves);
    for (std::size_t i = 0; i < leaves; ++i) {
      Node& b = nodes[leaves + i];
      b.empty = i >= count;
      if (b.empty) continue;
      const RayTimes& r = *rays[i];
      for (int a = 0; a < 3; ++a) {
        b.t0_lo[a] = r.t0[a] * kShrink;
        b.td_lo[a] = r.td[a] * kShrink;
        b.t0_hi[a] = r.t0[a] * kGrow;
        b.td_hi[a] = r.td[a] * kGrow;
      }
      b.length_lo = b.length_hi = r.length;
    }
    for (std::size_t v = leaves - 1; v >= 1; --v) {
      const Node &l = nodes[2 * v], &r = nodes[2 * v + 1];
      Node& b = nodes[v];
      if (r.empty) {
        b = l;
        continue;
      }
      for (int a = 0; a < 3; ++a) {
        b.t0_lo[a] = std::min(l.t0_lo[a], r.t0_lo[a]);
        b.td_lo[a] = std::min(l.td_lo[a], r.td_lo[a]);
        b.t0_hi[a] = std::max(l.t0_hi[a], r.t0_hi[a]);
        b.td_hi[a] = std::max(l.td_hi[a], r.td_hi[a]);
      }
      b.length_lo = std::min(l.length_lo, r.length_lo);
      b.length_hi = std::max(l.length_hi, r.length_hi);
      b.empty = false;
    }
  }

  // Breadth first over the states (n0, n1, n2) the bundle's rays pass: each visited state's
  // successors are the next voxel on each axis. Returns false if a visited voxel lies outside the
  // grid.
  bool walk(const RayTimes* const* bundle, std::size_t size, const VoxelKey& origin_key,
            const int step[3], MarkGrid& grid) {
    build(bundle, size);
    if (stamp.size() != std::size_t(grid.words.size()) * 64) {
      stamp.assign(grid.words.size() * 64, 0);
      bundle_id = 0;
    }
    if (++bundle_id == 0) {  // wrapped: forget all stamps
      std::fill(stamp.begin(), stamp.end(), 0);
      bundle_id = 1;
    }
    layer.assign(1, State{{0, 0, 0}, 0});  // the origin's voxel, marked by the caller
    bool inside = true;
    while (!layer.empty()) {
      next.clear();
      for (const State& s : layer)
        for (int a = 0; a < 3; ++a) {
          int n[3] = {s.n[0], s.n[1], s.n[2]};
          ++n[a];
          VoxelKey key;
          for (int b = 0; b < 3; ++b) key.k[b] = std::uint16_t(origin_key.k[b] + step[b] * n[b]);
          if (!grid.contains(key)) {
            if (search(1, n) != kNone) inside = false;
            continue;
          }
          const std::size_t word = grid.word(key);
          const std::size_t index = word * 64 + std::size_t(std::countr_zero(MarkGrid::bit(key)));
          if (stamp[index] == bundle_id) continue;
          stamp[index] = bundle_id;
          const std::uint32_t w = witness(s.witness, n);
          if (w == kNone) continue;
          grid.mark(key);
          next.push_back(State{{std::int16_t(n[0]), std::int16_t(n[1]), std::int16_t(n[2])}, w});
        }
      layer.swap(next);
    }
    return inside;
  }
};

thread_local Walker t_walker;

double secondsSince(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

}  // namespace

bool markRayBundles(const KeyCoder& coder, const Eigen::Vector3f& origin,
                    std::span<const Eigen::Vector3f> ends, double reach, MarkGrid& grid,
                    BundleScratch& scratch) {
  const auto t_start = std::chrono::steady_clock::now();
  VoxelKey origin_key;
  if (!grid.reset(coder, origin, reach) || !coder.key(origin.cast<double>(), origin_key))
    return false;
  const std::size_t n = ends.size();
  PreparedRays& prepared = scratch.prepared;
  if (!prepareRays(coder, origin, ends, prepared)) return false;
  scratch.tile.resize(n);
  // Tiles: octant and gnomonic coordinates of the float direction.
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 8192),
                    [&](const tbb::blocked_range<std::size_t>& range) {
                      for (std::size_t i = range.begin(); i < range.end(); ++i) {
                        const std::uint8_t kind = prepared.kind[i];
                        if (kind != PreparedRays::kTraced) {
                          scratch.tile[i] = kind == PreparedRays::kInOrigin ? kNoTile : kFragile;
                          continue;
                        }
                        const auto& d = prepared.direction[i];
                        const float a[3] = {std::fabs(d[0]), std::fabs(d[1]), std::fabs(d[2])};
                        const float scale = float(kTiles) / (a[0] + a[1] + a[2]);
                        const int u = std::min(int(a[1] * scale), kTiles - 1);
                        const int v = std::min(int(a[2] * scale), kTiles - 1);
                        scratch.tile[i] = std::uint32_t(
                            (prepared.octant[i] * kTiles + u) * kTiles + v);
                      }
                    });

  // Stable counting sort into tiles (ray order inside a tile keeps image neighbours together).
  const std::size_t tiles = std::size_t(8) * kTiles * kTiles;
  scratch.tile_start.assign(tiles + 1, 0);
  scratch.fragile.clear();
  for (std::size_t i = 0; i < n; ++i) {
    const std::uint32_t t = scratch.tile[i];
    if (t == kFragile)
      scratch.fragile.push_back(std::uint32_t(i));
    else if (t != kNoTile)
      ++scratch.tile_start[t + 1];
  }
  for (std::size_t t = 0; t < tiles; ++t) scratch.tile_start[t + 1] += scratch.tile_start[t];
  const std::size_t bundled = scratch.tile_start[tiles];
  scratch.rays.resize(bundled);
  scratch.bundle_start.clear();
  scratch.bundle_octant.clear();
  for (std::size_t t = 0; t < tiles; ++t)
    for (std::uint32_t b = scratch.tile_start[t]; b < scratch.tile_start[t + 1]; b += kMaxBundle) {
      scratch.bundle_start.push_back(b);
      scratch.bundle_octant.push_back(std::uint8_t(t / (std::size_t(kTiles) * kTiles)));
    }
  scratch.bundle_start.push_back(std::uint32_t(bundled));
  {
    std::vector<std::uint32_t>& fill = scratch.tile_start;  // reused as write cursors
    for (std::size_t i = 0; i < n; ++i) {
      const std::uint32_t t = scratch.tile[i];
      if (t < kFragile) scratch.rays[fill[t]++] = &prepared.times[i];
    }
  }
  BundleStats& stats = scratch.stats;
  stats.rays += bundled + scratch.fragile.size();
  stats.fragile += scratch.fragile.size();
  stats.bundles += scratch.bundle_start.size() - 1;
  stats.prepare_seconds += secondsSince(t_start);
  const auto t_walk = std::chrono::steady_clock::now();

  if (bundled > 0) grid.mark(origin_key);
  std::atomic<bool> outside{false};
  std::atomic<std::size_t> tests{0}, exact{0};
  if (!markWalks(coder, origin, ends, scratch.fragile, grid))
    outside.store(true, std::memory_order_relaxed);
  tbb::parallel_for(
      tbb::blocked_range<std::size_t>(0, scratch.bundle_start.size() - 1, 1),
      [&](const tbb::blocked_range<std::size_t>& range) {
        Walker& w = t_walker;
        w.tests = w.exact = 0;
        for (std::size_t b = range.begin(); b < range.end(); ++b) {
          const std::uint8_t octant = scratch.bundle_octant[b];
          const int step[3] = {octant & 1 ? 1 : -1, octant & 2 ? 1 : -1, octant & 4 ? 1 : -1};
          const std::uint32_t first = scratch.bundle_start[b];
          if (!w.walk(&scratch.rays[first], scratch.bundle_start[b + 1] - first, origin_key, step,
                      grid))
            outside.store(true, std::memory_order_relaxed);
        }
        tests += w.tests;
        exact += w.exact;
      });
  stats.tests += tests.load();
  stats.exact += exact.load();
  stats.walk_seconds += secondsSince(t_walk);
  return !outside.load();
}

}  // namespace nbv
