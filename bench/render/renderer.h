// Ray-cast rendering of a camera rig with Embree, parallel over image tiles (TBB).
#pragma once

#include <nbv/types.h>

#include <cstdint>
#include <vector>

#include "render/appearance.h"
#include "render/materials.h"
#include "scene/embree_scene.h"
#include "scene/scene.h"

namespace nbv {

// One camera's images. depth is z-depth in metres along the optical axis, 0 = no return (a miss,
// or beyond the camera's range). labels hold class ids (the sky class for misses). rgb is 3 bytes
// per pixel, R G B.
struct Frame {
  int camera_index = 0;
  Transform world_T_camera = Transform::Identity();
  int width = 0;
  int height = 0;
  std::vector<float> depth;
  std::vector<std::uint8_t> labels;
  std::vector<std::uint8_t> rgb;
};

struct RenderOptions {
  bool depth = true;
  bool labels = true;
  bool rgb = true;
  Appearance appearance{};  // RGB only: light, palette, textures, style
};

class Renderer {
 public:
  Renderer(const EmbreeScene& embree, const SceneDescription& scene);

  void render(const Camera& camera, const Transform& world_T_body, Frame& out,
              const RenderOptions& options = {}) const;
  // All cameras of the rig at the UAV pose; frames is resized to the camera count.
  void renderRig(const Rig& rig, const Pose& pose, std::vector<Frame>& frames,
                 const RenderOptions& options = {}) const;

 private:
  const EmbreeScene& embree_;
  const SceneDescription& scene_;
  std::vector<MeshShape> shapes_;  // per mesh, what its geometry says about its texture
};

// Direction of the ray through pixel centre (x + 0.5, y + 0.5) in the camera frame, z = 1.
inline Vec3 pixelRay(const CameraIntrinsics& k, double x, double y) {
  return Vec3((x + 0.5 - k.cx) / k.fx, (y + 0.5 - k.cy) / k.fy, 1.0);
}

// The world-frame direction the renderer traces for pixel (x, y), bit for bit, given the camera's
// world rotation in float: benchmarks and tests that re-trace the same rays use this.
inline Eigen::Vector3f worldRayDirection(const Eigen::Matrix3f& world_R_camera,
                                         const CameraIntrinsics& k, int x, int y) {
  return world_R_camera * pixelRay(k, x, y).cast<float>();
}

}  // namespace nbv
