#include "map/voxel_blocks.h"

namespace nbv {

namespace {
std::size_t mix(std::uint64_t code) {
  std::uint64_t x = code * 0x9E3779B97F4A7C15ull;
  return std::size_t(x ^ (x >> 31));
}
}  // namespace

VoxelBlocks::VoxelBlocks() : codes_(1024, kEmpty), indices_(1024, 0) {}

std::size_t VoxelBlocks::slotOf(std::uint64_t code) const {
  const std::size_t mask = codes_.size() - 1;
  std::size_t i = mix(code) & mask;
  while (codes_[i] != kEmpty && codes_[i] != code) i = (i + 1) & mask;
  return i;
}

const VoxelBlock* VoxelBlocks::find(const VoxelKey& key) const {
  const std::size_t i = slotOf(blockCode(key));
  return codes_[i] == kEmpty ? nullptr : blocks_[indices_[i]].get();
}

VoxelBlock& VoxelBlocks::findOrCreate(const VoxelKey& key) {
  const std::uint64_t code = blockCode(key);
  std::size_t i = slotOf(code);
  if (codes_[i] != kEmpty) return *blocks_[indices_[i]];
  // Keep the load factor at most 1/2 so probe sequences stay short.
  if (2 * (blocks_.size() + 1) > codes_.size()) {
    grow();
    i = slotOf(code);
  }
  auto block = std::make_unique<VoxelBlock>();
  for (int a = 0; a < 3; ++a)
    block->origin[a] = std::uint16_t(key.k[a] & ~std::uint16_t(kBlockSide - 1));
  codes_[i] = code;
  indices_[i] = std::uint32_t(blocks_.size());
  blocks_.push_back(std::move(block));
  return *blocks_.back();
}

void VoxelBlocks::grow() {
  std::vector<std::uint64_t> old_codes(codes_.size() * 2, kEmpty);
  std::vector<std::uint32_t> old_indices(indices_.size() * 2, 0);
  old_codes.swap(codes_);
  old_indices.swap(indices_);
  for (std::size_t j = 0; j < old_codes.size(); ++j) {
    if (old_codes[j] == kEmpty) continue;
    const std::size_t i = slotOf(old_codes[j]);
    codes_[i] = old_codes[j];
    indices_[i] = old_indices[j];
  }
}

std::size_t VoxelBlocks::memoryBytes(int num_classes) const {
  std::size_t bytes = codes_.size() * (sizeof(std::uint64_t) + sizeof(std::uint32_t)) +
                      blocks_.capacity() * sizeof(std::unique_ptr<VoxelBlock>);
  for (const auto& b : blocks_) {
    bytes += sizeof(VoxelBlock);
    if (b->semantics) bytes += std::size_t(num_classes) * kBlockVoxels * sizeof(float);
  }
  return bytes;
}

}  // namespace nbv
