// Rendering by ray casting: 8 x 8 pixel tiles in parallel (TBB), each tile traced as four
// coherent 16-ray Embree packets of 4 x 4 pixels. Directions keep camera-frame z = 1 (pixelRay), so
// Embree's hit distance t is the z-depth itself. Every pixel is computed independently of the
// others, so the images do not depend on the thread count or tile order.
#include "render/renderer.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <limits>

namespace nbv {
namespace {

constexpr int kTile = 8;        // pixels per tile side: the unit of parallel work
constexpr int kPacketSide = 4;  // a packet is a 4 x 4 pixel block, as coherent as it gets
constexpr int kPacket = kPacketSide * kPacketSide;

// A fixed light from above and slightly to the side; only to make flat colours readable.
const Eigen::Vector3f kLight = Eigen::Vector3f(0.3f, 0.2f, 0.93f).normalized();

std::uint8_t toByte(float v) {
  return std::uint8_t(std::lround(std::clamp(v, 0.0f, 1.0f) * 255.0f));
}

}  // namespace

Renderer::Renderer(const EmbreeScene& embree, const SceneDescription& scene)
    : embree_(embree), scene_(scene) {}

void Renderer::render(const Camera& camera, const Transform& world_T_body, Frame& out,
                      const RenderOptions& options) const {
  const CameraIntrinsics& k = camera.intrinsics;
  const int w = k.width, h = k.height;
  const std::size_t n = std::size_t(w) * h;
  out.width = w;
  out.height = h;
  out.world_T_camera = world_T_body * camera.body_T_camera;
  out.depth.assign(options.depth ? n : 0, 0.0f);
  out.labels.assign(options.labels ? n : 0, kNoLabel);
  out.rgb.assign(options.rgb ? 3 * n : 0, 0);
  if (n == 0 || !(options.depth || options.labels || options.rgb)) return;

  const Eigen::Matrix3f rot = out.world_T_camera.linear().cast<float>();
  const Eigen::Vector3f origin = out.world_T_camera.translation().cast<float>();
  const std::uint8_t miss_label =
      scene_.classes.sky >= 0 ? std::uint8_t(scene_.classes.sky) : kNoLabel;
  const Eigen::Vector3f miss_colour =
      scene_.classes.sky >= 0 ? scene_.class_colours[scene_.classes.sky] : Eigen::Vector3f::Zero();
  const float min_range = float(k.min_range), max_range = float(k.max_range);
  const int tiles_x = (w + kTile - 1) / kTile, tiles_y = (h + kTile - 1) / kTile;
  const RTCScene scene = embree_.handle();

  tbb::parallel_for(
      tbb::blocked_range<int>(0, tiles_x * tiles_y), [&](const tbb::blocked_range<int>& r) {
        RTCIntersectContext context;
        rtcInitIntersectContext(&context);
        context.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
        for (int tile = r.begin(); tile != r.end(); ++tile) {
          const int tx = (tile % tiles_x) * kTile, ty = (tile / tiles_x) * kTile;
          for (int by = ty; by < std::min(ty + kTile, h); by += kPacketSide)
            for (int bx = tx; bx < std::min(tx + kTile, w); bx += kPacketSide) {
              alignas(64) int valid[kPacket];
              RTCRayHit16 rh;
              for (int i = 0; i < kPacket; ++i) {
                const int x = bx + i % kPacketSide, y = by + i / kPacketSide;
                valid[i] = x < w && y < h ? -1 : 0;
                const Vec3 d_cam = pixelRay(k, std::min(x, w - 1), std::min(y, h - 1));
                const Eigen::Vector3f d = rot * d_cam.cast<float>();
                rh.ray.org_x[i] = origin.x();
                rh.ray.org_y[i] = origin.y();
                rh.ray.org_z[i] = origin.z();
                rh.ray.dir_x[i] = d.x();
                rh.ray.dir_y[i] = d.y();
                rh.ray.dir_z[i] = d.z();
                rh.ray.tnear[i] = 0.0f;
                rh.ray.tfar[i] = std::numeric_limits<float>::infinity();
                rh.ray.time[i] = 0.0f;
                rh.ray.mask[i] = ~0u;
                rh.ray.id[i] = unsigned(i);
                rh.ray.flags[i] = 0;
                rh.hit.geomID[i] = RTC_INVALID_GEOMETRY_ID;
                rh.hit.instID[0][i] = RTC_INVALID_GEOMETRY_ID;
              }
              rtcIntersect16(valid, scene, &context, &rh);
              for (int i = 0; i < kPacket; ++i) {
                if (!valid[i]) continue;
                const int x = bx + i % kPacketSide, y = by + i / kPacketSide;
                const std::size_t p = std::size_t(y) * w + x;
                const unsigned geom = rh.hit.geomID[i];
                if (geom == RTC_INVALID_GEOMETRY_ID) {
                  if (options.labels) out.labels[p] = miss_label;
                  if (options.rgb)
                    for (int c = 0; c < 3; ++c) out.rgb[3 * p + c] = toByte(miss_colour[c]);
                  continue;
                }
                const float t = rh.ray.tfar[i];
                if (options.depth && t >= min_range && t <= max_range) out.depth[p] = t;
                if (options.labels) out.labels[p] = std::uint8_t(embree_.classOf(geom));
                if (options.rgb) {
                  const Eigen::Vector3f ng(rh.hit.Ng_x[i], rh.hit.Ng_y[i], rh.hit.Ng_z[i]);
                  const float len = ng.norm();
                  const float shade =
                      len > 0.0f ? 0.6f + 0.4f * std::abs(ng.dot(kLight)) / len : 1.0f;
                  const Eigen::Vector3f& colour = scene_.meshes[embree_.meshOf(geom)].colour;
                  for (int c = 0; c < 3; ++c) out.rgb[3 * p + c] = toByte(colour[c] * shade);
                }
              }
            }
        }
      });
}

void Renderer::renderRig(const Rig& rig, const Pose& pose, std::vector<Frame>& frames,
                         const RenderOptions& options) const {
  frames.resize(rig.cameras.size());
  const Transform world_T_body = pose.transform();
  for (std::size_t i = 0; i < rig.cameras.size(); ++i) {
    render(rig.cameras[i], world_T_body, frames[i], options);
    frames[i].camera_index = int(i);
  }
}

}  // namespace nbv
