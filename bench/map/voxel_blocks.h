// Storage of the semantic map: a hash of dense 8 x 8 x 8 voxel blocks, each a structure of
// arrays. Dense blocks keep neighbouring voxels of a ray in one cache-friendly chunk (one hash
// look-up per block crossed, not per voxel) and let later fast paths update whole blocks with
// vector code; the hash (open addressing, linear probing) keeps memory proportional to the
// observed volume. Per voxel: 4 B log-odds, 1 B flags, 8 B per-scan scratch (stamp and slot), and
// 4 B per class once any voxel of the block has a semantic update.
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <vector>

#include "map/voxel_key.h"

namespace nbv {

inline constexpr int kBlockShift = 3;
inline constexpr int kBlockSide = 1 << kBlockShift;
inline constexpr int kBlockVoxels = kBlockSide * kBlockSide * kBlockSide;

enum VoxelFlag : std::uint8_t { kObservedFlag = 1, kSemanticFlag = 2 };

struct VoxelBlock {
  std::uint16_t origin[3] = {0, 0, 0};  // key of the block's first voxel (multiples of 8)
  std::array<float, kBlockVoxels> log_odds{};
  std::array<std::uint8_t, kBlockVoxels> flags{};
  // Id of the last scan that touched the voxel: makes each voxel update once per scan without a
  // key set, and needs no clearing between scans.
  std::array<std::uint32_t, kBlockVoxels> stamp{};
  // When the voxel is an endpoint of the current scan: its index in the scan's accumulators.
  std::array<std::uint32_t, kBlockVoxels> slot{};
  // Class log-odds against the pivot, planar: semantics[k * kBlockVoxels + v]; null until needed.
  std::unique_ptr<float[]> semantics;
  // The map revision (SemanticMap::revision) after the last scan that changed one of its voxels:
  // caches of derived values (the grid gain evaluator's bricks) stay valid while it is older.
  std::uint64_t changed = 0;

  static int index(const VoxelKey& key) {
    constexpr int m = kBlockSide - 1;
    return (key.k[0] & m) | ((key.k[1] & m) << kBlockShift) | ((key.k[2] & m) << (2 * kBlockShift));
  }
  VoxelKey key(int index) const {
    constexpr int m = kBlockSide - 1;
    VoxelKey k;
    k.k[0] = std::uint16_t(origin[0] + (index & m));
    k.k[1] = std::uint16_t(origin[1] + ((index >> kBlockShift) & m));
    k.k[2] = std::uint16_t(origin[2] + ((index >> (2 * kBlockShift)) & m));
    return k;
  }
};

// Block coordinates (key >> 3 per axis, 13 bits each) packed into one integer.
inline std::uint64_t blockCode(const VoxelKey& key) {
  return (std::uint64_t(key.k[0] >> kBlockShift) << 26) |
         (std::uint64_t(key.k[1] >> kBlockShift) << 13) | std::uint64_t(key.k[2] >> kBlockShift);
}

class VoxelBlocks {
 public:
  VoxelBlocks();

  // Null when the block holding `key` does not exist.
  const VoxelBlock* find(const VoxelKey& key) const;
  VoxelBlock* find(const VoxelKey& key) {
    return const_cast<VoxelBlock*>(static_cast<const VoxelBlocks*>(this)->find(key));
  }
  // The block holding `key`, created (all voxels unobserved) if needed.
  VoxelBlock& findOrCreate(const VoxelKey& key);

  // Blocks in creation order, so iteration is deterministic for a given sequence of scans.
  const std::vector<std::unique_ptr<VoxelBlock>>& blocks() const { return blocks_; }
  std::size_t memoryBytes(int num_classes) const;

 private:
  static constexpr std::uint64_t kEmpty = ~std::uint64_t(0);
  std::size_t slotOf(std::uint64_t code) const;
  void grow();

  std::vector<std::uint64_t> codes_;    // open-addressing table: block code or kEmpty
  std::vector<std::uint32_t> indices_;  // index into blocks_ for each occupied table entry
  std::vector<std::unique_ptr<VoxelBlock>> blocks_;
};

}  // namespace nbv
