// The endpoint pass's first half: the in-range returns of a scan grouped into runs of consecutive
// rays that end in one voxel, with each run's summed hit log-odds, ray count and (with classes)
// summed class probabilities. A camera's scan arrives in pixel order and neighbouring pixels mostly
// end in one voxel, so a scan has several times fewer runs than rays, and the map's per-voxel work
// (block look-up, stamp, slot) is done once per run.
//
// Runs never cross a chunk of kEndpointChunk rays: chunks are independent (found in parallel) and,
// since the chunks are fixed by ray index, the sums are the same whatever the thread count. The
// sums run in ray order inside a run; a voxel's total is its runs' sums added in ray order.
#pragma once

#include <Eigen/Core>

#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "map/voxel_key.h"

namespace nbv {

constexpr std::size_t kEndpointChunk = 8192;

struct EndpointRun {
  VoxelKey key;             // KeyCoder::key of the rays' end points
  std::uint32_t count = 0;  // rays in the run
  double hits = 0.0;        // their hit log-odds, summed in ray order
};

struct EndpointRuns {
  std::vector<EndpointRun> runs;
  std::vector<double> probs;  // runs.size() x num_classes: each run's summed class probabilities
};

// The runs of rays [first, last): a ray joins when its end point has a key (KeyCoder::key true)
// and in_range[i - first] != 0 (OctoMap's range test, inRange). hit_log_odds has one value per ray
// of the scan; class_probs is empty or num_classes values per ray.
void findEndpointRuns(std::span<const Eigen::Vector3f> endpoints, std::size_t first,
                      std::size_t last, const std::uint8_t* in_range,
                      std::span<const float> hit_log_odds, std::span<const float> class_probs,
                      int num_classes, double inverse_resolution, EndpointRuns& out);

}  // namespace nbv
