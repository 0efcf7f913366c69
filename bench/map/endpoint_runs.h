// The endpoint pass's first half: the in-range returns of a scan per fixed chunk of rays, summed
// per end voxel (hit log-odds, ray count and, with classes, class probabilities). A camera's scan
// arrives in pixel order and neighbouring pixels mostly end in one voxel, so the rays are taken as
// runs of consecutive rays ending in one voxel (one sum in registers per run), and each run is
// folded into its voxel's entry of the chunk (a small hash table): the map's per-voxel work (block
// look-up, stamp, slot) is then done once per voxel and chunk, not once per ray or run. With noisy
// depth the runs are short (2.2 rays on the shipyard at M3) and the folding matters most.
//
// Chunks of kEndpointChunk rays are independent (found in parallel) and fixed by ray index, so
// the sums are the same whatever the thread count. Inside a chunk a run's rays are summed in ray
// order, and a voxel's runs in ray order onto its entry; a voxel's total is its chunks' entries
// added in chunk order.
#pragma once

#include <Eigen/Core>

#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "map/voxel_key.h"

namespace nbv {

constexpr std::size_t kEndpointChunk = 8192;

struct EndpointVoxel {
  VoxelKey key;             // KeyCoder::key of the rays' end points
  std::uint32_t count = 0;  // rays of the chunk ending in the voxel
  double hits = 0.0;        // their hit log-odds, summed run by run (see above)
};

struct EndpointRuns {
  std::vector<EndpointVoxel> voxels;  // in order of first appearance in the chunk
  std::vector<double> probs;  // voxels.size() x num_classes: each voxel's summed class probabilities
  std::size_t runs = 0;       // runs of consecutive rays ending in one voxel
};

// The end voxels of rays [first, last): a ray counts when its end point has a key (KeyCoder::key
// true) and in_range[i - first] != 0 (OctoMap's range test, inRange). hit_log_odds has one value
// per ray of the scan; class_probs is empty or num_classes values per ray.
void findEndpointRuns(std::span<const Eigen::Vector3f> endpoints, std::size_t first,
                      std::size_t last, const std::uint8_t* in_range,
                      std::span<const float> hit_log_odds, std::span<const float> class_probs,
                      int num_classes, double inverse_resolution, EndpointRuns& out);

}  // namespace nbv
