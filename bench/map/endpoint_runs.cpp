#include "map/endpoint_runs.h"

#include <algorithm>

#include "map/ray_times.h"

namespace nbv {

void findEndpointRuns(std::span<const Eigen::Vector3f> endpoints, std::size_t first,
                      std::size_t last, const std::uint8_t* in_range,
                      std::span<const float> hit_log_odds, std::span<const float> class_probs,
                      int num_classes, double inverse_resolution, EndpointRuns& out) {
  out.runs.clear();
  out.probs.clear();
  const bool semantic = !class_probs.empty() && num_classes > 0;
  // The open run's sums live in locals (not in out.runs.back(), which would cost a store and a
  // load per ray) until it ends.
  VoxelKey key_open;
  std::uint32_t count = 0;
  double hits = 0.0;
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
        if (count > 0) out.runs.push_back({key_open, count, hits});
        key_open = key;
        count = 0;
        hits = 0.0;
        if (semantic) out.probs.resize(out.probs.size() + std::size_t(num_classes), 0.0);
      }
      hits += double(hit_log_odds[i]);
      ++count;
      if (semantic) {
        double* sum = out.probs.data() + out.probs.size() - std::size_t(num_classes);
        const float* p = class_probs.data() + i * std::size_t(num_classes);
        for (int k = 0; k < num_classes; ++k) sum[k] += double(p[k]);
      }
    }
  }
  if (count > 0) out.runs.push_back({key_open, count, hits});
}

}  // namespace nbv
