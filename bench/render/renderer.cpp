// Rendering by ray casting: 8 x 8 pixel tiles in parallel (TBB), each tile traced as four
// coherent 16-ray Embree packets of 4 x 4 pixels. Directions keep camera-frame z = 1 (pixelRay), so
// Embree's hit distance t is the z-depth itself. RGB adds one shadow packet (rtcOccluded16) per
// primary packet for the pixels that face the sun, then procedural texture and shading per pixel.
// Packets are fixed 4 x 4 pixel blocks and every pixel's colour depends only on its own rays and
// world point (hashed noise, no shared random state), so images do not depend on the thread count
// or tile order.
#include "render/renderer.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "render/shading.h"

namespace nbv {
namespace {

constexpr int kTile = 8;        // pixels per tile side: the unit of parallel work
constexpr int kPacketSide = 4;  // a packet is a 4 x 4 pixel block, as coherent as it gets
constexpr int kPacket = kPacketSide * kPacketSide;

struct Job {
  // pixelRay is separable: its x and y components, per column and row, in float. The products
  // with the rotation then give worldRayDirection's bits without two double divisions per ray.
  const float* ray_x;
  const float* ray_y;
  int w, h;
  Eigen::Matrix3f rot;
  Eigen::Vector3f origin;
  float min_range, max_range;
  std::uint8_t miss_label;
  RTCScene scene;
  const EmbreeScene* embree;
  const RenderOptions* options;
  const std::vector<MeshLook>* looks;
  // Output pointers, held here because byte stores may alias anything: through out.rgb the
  // compiler would reload the vector's data pointer before every store.
  float* depth;
  std::uint8_t* labels;
  std::uint8_t* rgb;
};

// One 4 x 4 packet at (bx, by): primary rays; with kRgb also shadow rays and shading.
template <bool kRgb>
void tracePacket(const Job& j, RTCIntersectContext& context, int bx, int by) {
  alignas(64) int valid[kPacket];
  RTCRayHit16 rh;
  for (int i = 0; i < kPacket; ++i) {
    const int x = bx + i % kPacketSide, y = by + i / kPacketSide;
    valid[i] = x < j.w && y < j.h ? -1 : 0;
    const Eigen::Vector3f d =
        j.rot * Eigen::Vector3f(j.ray_x[std::min(x, j.w - 1)], j.ray_y[std::min(y, j.h - 1)], 1.0f);
    rh.ray.org_x[i] = j.origin.x();
    rh.ray.org_y[i] = j.origin.y();
    rh.ray.org_z[i] = j.origin.z();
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
  rtcIntersect16(valid, j.scene, &context, &rh);
  const RenderOptions& o = *j.options;
  float* const depth = j.depth;
  std::uint8_t* const labels = j.labels;
  for (int i = 0; i < kPacket; ++i) {
    if (!valid[i]) continue;
    const int x = bx + i % kPacketSide, y = by + i / kPacketSide;
    const std::size_t p = std::size_t(y) * j.w + x;
    const unsigned geom = rh.hit.geomID[i];
    if (geom == RTC_INVALID_GEOMETRY_ID) {
      if (o.labels) labels[p] = j.miss_label;
      continue;
    }
    const float t = rh.ray.tfar[i];
    if (o.depth && t >= j.min_range && t <= j.max_range) depth[p] = t;
    if (o.labels) labels[p] = std::uint8_t(j.embree->classOf(geom));
  }
  if constexpr (kRgb) {
    const Appearance& a = o.appearance;
    std::uint8_t* const rgb = j.rgb;
    alignas(64) int lit[kPacket];
    alignas(64) float nx[kPacket], ny[kPacket], nz[kPacket];
    RTCRay16 shadow;
    for (int i = 0; i < kPacket; ++i) {
      lit[i] = 0;
      if (!valid[i] || rh.hit.geomID[i] == RTC_INVALID_GEOMETRY_ID) continue;
      const Eigen::Vector3f d(rh.ray.dir_x[i], rh.ray.dir_y[i], rh.ray.dir_z[i]);
      Eigen::Vector3f n(rh.hit.Ng_x[i], rh.hit.Ng_y[i], rh.hit.Ng_z[i]);
      const float len2 = n.squaredNorm();
      n = len2 > 0.0f ? Eigen::Vector3f(n * (1.0f / std::sqrt(len2)))
                      : Eigen::Vector3f(-d.normalized());
      if (n.dot(d) > 0.0f) n = -n;  // face the viewer: meshes are two-sided
      nx[i] = n.x();
      ny[i] = n.y();
      nz[i] = n.z();
      if (!(a.shadows && n.dot(a.sun_direction) > 0.0f)) continue;
      lit[i] = -1;
      const float t = rh.ray.tfar[i];
      // Lift the origin off the surface by a margin that grows with distance (float precision).
      const Eigen::Vector3f q = j.origin + t * d + (2e-3f + 2e-5f * t) * n;
      shadow.org_x[i] = q.x();
      shadow.org_y[i] = q.y();
      shadow.org_z[i] = q.z();
      shadow.dir_x[i] = a.sun_direction.x();
      shadow.dir_y[i] = a.sun_direction.y();
      shadow.dir_z[i] = a.sun_direction.z();
      shadow.tnear[i] = 0.0f;
      shadow.tfar[i] = std::numeric_limits<float>::infinity();
      shadow.time[i] = 0.0f;
      shadow.mask[i] = ~0u;
      shadow.id[i] = unsigned(i);
      shadow.flags[i] = 0;
    }
    if (a.shadows && std::any_of(lit, lit + kPacket, [](int v) { return v != 0; }))
      rtcOccluded16(lit, j.scene, &context, &shadow);
    for (int i = 0; i < kPacket; ++i) {
      if (!valid[i]) continue;
      const int x = bx + i % kPacketSide, y = by + i / kPacketSide;
      const std::size_t p = std::size_t(y) * j.w + x;
      const Eigen::Vector3f d(rh.ray.dir_x[i], rh.ray.dir_y[i], rh.ray.dir_z[i]);
      const auto unit = [&] { return Eigen::Vector3f(d * (1.0f / std::sqrt(d.squaredNorm()))); };
      const unsigned geom = rh.hit.geomID[i];
      Eigen::Vector3f c;
      if (geom == RTC_INVALID_GEOMETRY_ID) {
        c = skyColour(a, unit());
      } else {
        const Eigen::Vector3f n(nx[i], ny[i], nz[i]);
        // Without shadows every pixel facing the sun is lit; with them, the occlusion ray decides
        // (Embree sets tfar to -inf for an occluded ray).
        const bool sunlit =
            a.shadows ? lit[i] != 0 && shadow.tfar[i] >= 0.0f : n.dot(a.sun_direction) > 0.0f;
        const Eigen::Vector3f hit = j.origin + rh.ray.tfar[i] * d;
        const MeshLook& m = (*j.looks)[j.embree->meshOf(geom)];
        const Eigen::Vector3f base = albedo(a, m, hit, n);
        c = m.surface == Surface::kWater ? shadeWater(a, base, n, unit(), sunlit)
                                         : shadeLambert(a, base, n, sunlit);
      }
      const std::uint8_t r = encodeGamma(c.x()), g = encodeGamma(c.y()), bl = encodeGamma(c.z());
      rgb[3 * p] = r;
      rgb[3 * p + 1] = g;
      rgb[3 * p + 2] = bl;
    }
  }
}

}  // namespace

Renderer::Renderer(const EmbreeScene& embree, const SceneDescription& scene)
    : embree_(embree), scene_(scene), shapes_(meshShapes(scene)) {}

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

  const std::vector<MeshLook> looks =
      options.rgb ? meshLooks(scene_, shapes_, options.appearance) : std::vector<MeshLook>{};
  std::vector<float> ray_x(w), ray_y(h);
  for (int x = 0; x < w; ++x) ray_x[x] = float(pixelRay(k, x, 0).x());
  for (int y = 0; y < h; ++y) ray_y[y] = float(pixelRay(k, 0, y).y());
  Job job{ray_x.data(),
          ray_y.data(),
          w,
          h,
          out.world_T_camera.linear().cast<float>(),
          out.world_T_camera.translation().cast<float>(),
          float(k.min_range),
          float(k.max_range),
          scene_.classes.sky >= 0 ? std::uint8_t(scene_.classes.sky) : kNoLabel,
          embree_.handle(),
          &embree_,
          &options,
          &looks,
          out.depth.data(),
          out.labels.data(),
          out.rgb.data()};
  const int tiles_x = (w + kTile - 1) / kTile, tiles_y = (h + kTile - 1) / kTile;

  tbb::parallel_for(tbb::blocked_range<int>(0, tiles_x * tiles_y),
                    [&](const tbb::blocked_range<int>& r) {
                      RTCIntersectContext context;
                      rtcInitIntersectContext(&context);
                      context.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
                      for (int tile = r.begin(); tile != r.end(); ++tile) {
                        const int tx = (tile % tiles_x) * kTile, ty = (tile / tiles_x) * kTile;
                        for (int by = ty; by < std::min(ty + kTile, h); by += kPacketSide)
                          for (int bx = tx; bx < std::min(tx + kTile, w); bx += kPacketSide) {
                            if (options.rgb)
                              tracePacket<true>(job, context, bx, by);
                            else
                              tracePacket<false>(job, context, bx, by);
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
