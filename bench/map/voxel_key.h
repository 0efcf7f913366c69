// Voxel keys in OctoMap's key space, so our map, OctoMap baselines and exported .ot files agree
// cell for cell: key = floor(coordinate / resolution) + 2^15 on each axis (16-bit, depth 16).
#pragma once

#include <cmath>
#include <cstdint>
#include <functional>

#include <nbv/types.h>

namespace nbv {

struct VoxelKey {
  std::uint16_t k[3] = {0, 0, 0};
  bool operator==(const VoxelKey& o) const {
    return k[0] == o.k[0] && k[1] == o.k[1] && k[2] == o.k[2];
  }
  std::uint64_t packed() const {
    return (std::uint64_t(k[0]) << 32) | (std::uint64_t(k[1]) << 16) | std::uint64_t(k[2]);
  }
};

struct VoxelKeyHash {
  std::size_t operator()(const VoxelKey& key) const {
    std::uint64_t x = key.packed() * 0x9E3779B97F4A7C15ull;
    return std::size_t(x ^ (x >> 29));
  }
};

class KeyCoder {
 public:
  static constexpr int kMaxValue = 32768;  // OctoMap's tree_max_val for depth 16

  explicit KeyCoder(double resolution = 0.4) : resolution_(resolution), inv_(1.0 / resolution) {}
  double resolution() const { return resolution_; }

  // False when the coordinate is outside the 16-bit key range.
  bool key(const Vec3& p, VoxelKey& out) const {
    for (int i = 0; i < 3; ++i) {
      const int v = int(std::floor(inv_ * p[i])) + kMaxValue;
      if (v < 0 || v >= 2 * kMaxValue) return false;
      out.k[i] = std::uint16_t(v);
    }
    return true;
  }
  VoxelKey key(const Vec3& p) const {
    VoxelKey k;
    key(p, k);
    return k;
  }
  double centre(std::uint16_t k) const { return (double(int(k) - kMaxValue) + 0.5) * resolution_; }
  Vec3 centre(const VoxelKey& key) const {
    return Vec3(centre(key.k[0]), centre(key.k[1]), centre(key.k[2]));
  }

 private:
  double resolution_;
  double inv_;
};

}  // namespace nbv
