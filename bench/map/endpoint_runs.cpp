#include "map/endpoint_runs.h"

#include <algorithm>
#include <array>
#include <stdexcept>
#include <string>

#include "map/ray_times.h"

namespace nbv {

namespace {

// Open addressing on VoxelKey::packed, sized for a chunk whose every ray ends in its own voxel
// (load at most 1/2); cleared through the list of used slots.
struct VoxelTable {
  static constexpr std::size_t kSize = 2 * kEndpointChunk;
  static constexpr std::uint32_t kFree = ~std::uint32_t(0);
  std::vector<std::uint64_t> code = std::vector<std::uint64_t>(kSize);
  std::vector<std::uint32_t> entry = std::vector<std::uint32_t>(kSize, kFree);
  std::vector<std::uint32_t> used;

  // The slot of `key`: its entry, or a free slot where it goes.
  std::size_t slot(const VoxelKey& key) const {
    const std::uint64_t c = key.packed();
    std::size_t i = VoxelKeyHash{}(key) & (kSize - 1);
    while (entry[i] != kFree && code[i] != c) i = (i + 1) & (kSize - 1);
    return i;
  }
  void clear() {
    for (std::uint32_t i : used) entry[i] = kFree;
    used.clear();
  }
};

}  // namespace

void findEndpointRuns(std::span<const Eigen::Vector3f> endpoints, std::size_t first,
                      std::size_t last, const std::uint8_t* in_range,
                      std::span<const float> hit_log_odds, std::span<const float> class_probs,
                      int num_classes, double inverse_resolution, EndpointRuns& out) {
  out.voxels.clear();
  out.probs.clear();
  out.runs = 0;
  const bool semantic = !class_probs.empty() && num_classes > 0;
  if (semantic && num_classes > kMaxClasses)
    throw std::invalid_argument("findEndpointRuns: " + std::to_string(num_classes) +
                                " classes; at most " + std::to_string(kMaxClasses));
  const std::size_t k_n = semantic ? std::size_t(num_classes) : 0;
  thread_local VoxelTable table;
  table.clear();
  // The open run's sums live in locals until it ends; then they join its voxel's entry.
  VoxelKey key_open;
  std::uint32_t count = 0;
  double hits = 0.0;
  std::array<double, kMaxClasses> probs{};
  auto fold = [&] {
    ++out.runs;
    const std::size_t i = table.slot(key_open);
    if (table.entry[i] == VoxelTable::kFree) {
      table.code[i] = key_open.packed();
      table.entry[i] = std::uint32_t(out.voxels.size());
      table.used.push_back(std::uint32_t(i));
      out.voxels.push_back({key_open, count, hits});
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
      VoxelKey key;
      for (int a = 0; a < 3; ++a) key.k[a] = std::uint16_t(keys[a][j]);
      const std::size_t i = c0 + j;
      if (count == 0 || !(key == key_open)) {
        if (count > 0) fold();
        key_open = key;
        count = 0;
        hits = 0.0;
        std::fill(probs.begin(), probs.begin() + std::ptrdiff_t(k_n), 0.0);
      }
      hits += double(hit_log_odds[i]);
      ++count;
      const float* p = class_probs.data() + i * k_n;
      for (std::size_t k = 0; k < k_n; ++k) probs[k] += double(p[k]);
    }
  }
  if (count > 0) fold();
}

}  // namespace nbv
