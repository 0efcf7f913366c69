#include "map/endpoint_runs.h"

#include <algorithm>
#include <array>

#include "map/ray_times.h"

namespace nbv {

namespace {

constexpr int kMaxSumClasses = 16;  // SemanticMap's class limit

// Open addressing on the packed key, sized for a chunk whose every ray ends in its own voxel (load
// at most 1/2); cleared through the list of used slots.
struct VoxelTable {
  static constexpr std::size_t kSize = 2 * kEndpointChunk;
  std::vector<std::uint64_t> code = std::vector<std::uint64_t>(kSize);
  std::vector<std::uint32_t> entry = std::vector<std::uint32_t>(kSize, kFree);
  std::vector<std::uint32_t> used;
  static constexpr std::uint32_t kFree = ~std::uint32_t(0);

  // The slot of `c`: its entry, or a free slot where it goes.
  std::size_t slot(std::uint64_t c) const {
    std::size_t i = std::size_t((c * 0x9E3779B97F4A7C15ull) >> 50) & (kSize - 1);
    while (entry[i] != kFree && code[i] != c) i = (i + 1) & (kSize - 1);
    return i;
  }
  void clear() {
    for (std::uint32_t i : used) entry[i] = kFree;
    used.clear();
  }
};

std::uint64_t packed(const std::int32_t (&keys)[3][kRayChunk], std::size_t j) {
  return std::uint64_t(std::uint16_t(keys[0][j])) |
         std::uint64_t(std::uint16_t(keys[1][j])) << 16 |
         std::uint64_t(std::uint16_t(keys[2][j])) << 32;
}

VoxelKey keyOf(std::uint64_t code) {
  VoxelKey key;
  for (int a = 0; a < 3; ++a) key.k[a] = std::uint16_t(code >> (16 * a));
  return key;
}

}  // namespace

void findEndpointRuns(std::span<const Eigen::Vector3f> endpoints, std::size_t first,
                      std::size_t last, const std::uint8_t* in_range,
                      std::span<const float> hit_log_odds, std::span<const float> class_probs,
                      int num_classes, double inverse_resolution, EndpointRuns& out) {
  out.voxels.clear();
  out.probs.clear();
  out.runs = 0;
  const bool semantic = !class_probs.empty() && num_classes > 0;
  const std::size_t k_n = semantic ? std::size_t(std::min(num_classes, kMaxSumClasses)) : 0;
  thread_local VoxelTable table;
  table.clear();
  // The open run's sums live in locals until it ends; then they join its voxel's entry.
  std::uint64_t code_open = 0;
  std::uint32_t count = 0;
  double hits = 0.0;
  std::array<double, kMaxSumClasses> probs{};
  auto fold = [&] {
    ++out.runs;
    const std::size_t i = table.slot(code_open);
    if (table.entry[i] == VoxelTable::kFree) {
      table.code[i] = code_open;
      table.entry[i] = std::uint32_t(out.voxels.size());
      table.used.push_back(std::uint32_t(i));
      out.voxels.push_back({keyOf(code_open), count, hits});
      out.probs.insert(out.probs.end(), probs.begin(), probs.begin() + std::ptrdiff_t(k_n));
      return;
    }
    EndpointVoxel& v = out.voxels[table.entry[i]];
    v.count += count;
    v.hits += hits;
    double* sum = out.probs.data() + std::size_t(table.entry[i]) * k_n;
    for (std::size_t k = 0; k < k_n; ++k) sum[k] += probs[k];
  };
  std::int32_t keys[3][kRayChunk];
  std::uint8_t flags[kRayChunk];
  for (std::size_t c0 = first; c0 < last; c0 += kRayChunk) {
    const std::size_t m = std::min(kRayChunk, last - c0);
    endKeys(endpoints.data() + c0, m, inverse_resolution, 0.0, keys, flags);
    const std::uint8_t* within = in_range + (c0 - first);
    for (std::size_t j = 0; j < m; ++j) {
      if ((flags[j] & kEndOffKeys) || !within[j]) continue;
      const std::uint64_t code = packed(keys, j);
      const std::size_t i = c0 + j;
      if (count == 0 || code != code_open) {
        if (count > 0) fold();
        code_open = code;
        count = 0;
        hits = 0.0;
        std::fill(probs.begin(), probs.begin() + std::ptrdiff_t(k_n), 0.0);
      }
      hits += double(hit_log_odds[i]);
      ++count;
      const float* p = class_probs.data() + i * std::size_t(semantic ? num_classes : 0);
      for (std::size_t k = 0; k < k_n; ++k) probs[k] += double(p[k]);
    }
  }
  if (count > 0) fold();
}

}  // namespace nbv
