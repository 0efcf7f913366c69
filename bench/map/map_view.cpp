#include "map/map_view.h"

#include <algorithm>
#include <stdexcept>
#include <string>

#include "map/ray_keys.h"

namespace nbv {

void SemanticMapView::query(std::span<const Vec3> points, std::span<VoxelState> out) const {
  if (out.size() != points.size())
    throw std::invalid_argument("MapView::query: " + std::to_string(points.size()) +
                                " points but room for " + std::to_string(out.size()) + " states");
  const KeyCoder& coder = map_.coder();
  for (std::size_t i = 0; i < points.size(); ++i) {
    VoxelKey key;
    out[i] = coder.key(points[i], key) ? map_.state(key) : VoxelState{};
  }
}

bool SemanticMapView::classProbabilities(const Vec3& p, std::span<float> out) const {
  VoxelKey key;
  if (!map_.coder().key(p, key)) {
    if (int(out.size()) != map_.numClasses())
      throw std::invalid_argument("MapView::classProbabilities: output has " +
                                  std::to_string(out.size()) + " entries; the map has " +
                                  std::to_string(map_.numClasses()) + " classes");
    std::fill(out.begin(), out.end(), out.empty() ? 0.0f : 1.0f / float(out.size()));
    return false;
  }
  return map_.classProbabilities(key, out);
}

std::size_t SemanticMapView::traverse(const Vec3& origin, const Vec3& end,
                                      const RayVisitor& visit) const {
  const KeyCoder& coder = map_.coder();
  std::size_t visited = 0;
  bool stopped = false;
  const bool ok =
      forEachRayKey(coder, origin.cast<float>(), end.cast<float>(), [&](const VoxelKey& key) {
        ++visited;
        stopped = !visit(coder.centre(key), map_.state(key));
        return !stopped;
      });
  if (!ok || stopped) return visited;
  const VoxelKey end_key = coder.key(Vec3(end.cast<float>().cast<double>()));
  visit(coder.centre(end_key), map_.state(end_key));
  return visited + 1;
}

}  // namespace nbv
