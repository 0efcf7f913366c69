// Ray-cast rendering of a camera rig with Embree, parallel over image tiles (TBB).
#pragma once

#include <cstdint>
#include <vector>

#include <nbv/types.h>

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
};

// Direction of the ray through pixel centre (x + 0.5, y + 0.5) in the camera frame, z = 1.
inline Vec3 pixelRay(const CameraIntrinsics& k, double x, double y) {
  return Vec3((x + 0.5 - k.cx) / k.fx, (y + 0.5 - k.cy) / k.fy, 1.0);
}

}  // namespace nbv
