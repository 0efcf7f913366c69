#include "loop/world.h"

namespace nbv {

World::World(const std::string& scene_path, double map_resolution)
    : scene_(loadScene(scene_path)), coder_(map_resolution) {
  embree_ = std::make_unique<EmbreeScene>(scene_);
  renderer_ = std::make_unique<Renderer>(*embree_, scene_);
  bullet_ = std::make_unique<BulletWorld>(scene_);
  surface_ = computeSurfaceVoxels(scene_, coder_, scene_.assessment);
}

}  // namespace nbv
