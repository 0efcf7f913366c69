// The voxels a scan's rays cross, marked in a dense bit grid around the sensor. Marking is
// idempotent, so the marked set is the union of the rays' voxel sets whatever the thread count or
// the order the rays are taken in: the fast fusion paths give the identical map to the serial one
// (same keys, same single update per voxel and scan).
#pragma once

#include <Eigen/Core>
#include <atomic>
#include <cstdint>
#include <span>
#include <vector>

#include "map/voxel_blocks.h"
#include "map/voxel_key.h"

namespace nbv {

// A dense box of voxel keys, lo .. lo + 8 * blocks - 1 on each axis, one bit per voxel, stored
// block by block: the 512 bits of an 8 x 8 x 8 map block are one 64-byte chunk (8 words, word = z,
// bit = x + 8 y), so a block's marks are one cache line and the merge can skip empty blocks.
struct MarkGrid {
  static constexpr int kWordsPerBlock = kBlockVoxels / 64;

  int lo[3] = {0, 0, 0};  // multiples of kBlockSide
  int blocks = 0;         // blocks per axis
  std::vector<std::uint64_t> words;

  // Sizes the grid to hold every voxel within `reach` metres of `origin`, plus two voxels of slack
  // (the traversal's float arithmetic may stray one voxel past the ray), and clears it. False when
  // the box would leave the key space.
  bool reset(const KeyCoder& coder, const Eigen::Vector3f& origin, double reach);

  int side() const { return blocks * kBlockSide; }
  bool contains(const VoxelKey& key) const {
    const unsigned s = unsigned(side());
    return unsigned(key.k[0] - lo[0]) < s && unsigned(key.k[1] - lo[1]) < s &&
           unsigned(key.k[2] - lo[2]) < s;
  }
  // Word index and bit of a key inside the grid.
  std::size_t word(const VoxelKey& key) const {
    const int x = key.k[0] - lo[0], y = key.k[1] - lo[1], z = key.k[2] - lo[2];
    const std::size_t block =
        std::size_t(x >> kBlockShift) +
        std::size_t(blocks) *
            (std::size_t(y >> kBlockShift) + std::size_t(blocks) * std::size_t(z >> kBlockShift));
    return block * kWordsPerBlock + std::size_t(z & (kBlockSide - 1));
  }
  static std::uint64_t bit(const VoxelKey& key) {
    return std::uint64_t(1) << ((key.k[0] & (kBlockSide - 1)) |
                                ((key.k[1] & (kBlockSide - 1)) << kBlockShift));
  }
  // Thread-safe; reads first so voxels every ray crosses (near the sensor) cost no cache-line
  // ping-pong between threads.
  void mark(const VoxelKey& key) {
    std::atomic_ref<std::uint64_t> w(words[word(key)]);
    const std::uint64_t b = bit(key);
    if (!(w.load(std::memory_order_relaxed) & b)) w.fetch_or(b, std::memory_order_relaxed);
  }
  // mark() for one thread owning the grid (no atomic operation).
  void markOwned(const VoxelKey& key) { words[word(key)] |= bit(key); }
  bool marked(const VoxelKey& key) const { return words[word(key)] & bit(key); }
  // Key of the first voxel of grid block `block` (index in words / kWordsPerBlock).
  VoxelKey blockOrigin(std::size_t block) const {
    VoxelKey k;
    const std::size_t b = std::size_t(blocks);
    k.k[0] = std::uint16_t(lo[0] + int(block % b) * kBlockSide);
    k.k[1] = std::uint16_t(lo[1] + int((block / b) % b) * kBlockSide);
    k.k[2] = std::uint16_t(lo[2] + int(block / (b * b)) * kBlockSide);
    return k;
  }
};

// Marks the voxels of one OctoMap walk origin -> end (end voxel excluded); thread-safe. False when
// the walk leaves the grid (it stops there, so the marks are incomplete).
bool markWalk(const KeyCoder& coder, const Eigen::Vector3f& origin, const Eigen::Vector3f& end,
              MarkGrid& grid);

// markWalk for the rays ends[i], i in `which`, in parallel. False when one leaves the grid.
bool markWalks(const KeyCoder& coder, const Eigen::Vector3f& origin,
               std::span<const Eigen::Vector3f> ends, std::span<const std::uint32_t> which,
               MarkGrid& grid);

// Resets `grid` around `origin` (see MarkGrid::reset) and marks the voxels each ray origin ->
// ends[i] crosses, one OctoMap traversal per ray, rays in parallel (end voxel excluded). Returns
// false when the box would leave the key space or a ray leaves the box (then the marks are
// incomplete); the caller then uses the serial path.
bool markRays(const KeyCoder& coder, const Eigen::Vector3f& origin,
              std::span<const Eigen::Vector3f> ends, double reach, MarkGrid& grid);

}  // namespace nbv
