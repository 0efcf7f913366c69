// RGB: shadows, sky gradient, seeded looks, styles, and independence of the thread count.
#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <cmath>
#include <set>

#include "render/appearance.h"
#include "render/renderer.h"
#include "render/rig.h"
#include "render/shading.h"
#include "test_meshes.h"

namespace nbv {
namespace {

constexpr int kUnknown = 0, kSky = 1, kFloor = 2, kVessel = 3, kWall = 4;

using test::boxMesh;
using test::quadMesh;

SceneDescription baseScene() {
  SceneDescription s;
  s.classes = paperClasses();
  s.class_colours = {
      {0.5f, 0.5f, 0.5f}, {0.2f, 0.4f, 1.0f}, {0.4f, 0.4f, 0.4f}, {1, 0, 0}, {0, 1, 0}};
  return s;
}

// A 40 x 40 m floor at z = 0, optionally with a slab floating at z = 3..3.5 over |x|, |y| <= 1.
SceneDescription floorScene(bool occluder) {
  SceneDescription s = baseScene();
  s.meshes.push_back(
      quadMesh({-20, -20, 0}, {20, -20, 0}, {20, 20, 0}, {-20, 20, 0}, kFloor, "floor"));
  if (occluder) s.meshes.push_back(boxMesh({-1, -1, 3}, {1, 1, 3.5f}, kUnknown, "slab"));
  return s;
}

// A floor, a wall (Harbor wall), a hull-like box (Vessel), a container and a puddle.
SceneDescription dockScene() {
  SceneDescription s = floorScene(false);
  s.meshes.push_back(
      quadMesh({30, -20, 0}, {30, 20, 0}, {30, 20, 8}, {30, -20, 8}, kWall, "walls"));
  s.meshes.push_back(boxMesh({10, -4, 1}, {25, 4, 7}, kVessel, "vessel"));
  TriangleMesh container = boxMesh({4, 5, 0}, {10, 7.5f, 2.6f}, kUnknown, "container_0");
  container.colour = {0.2f, 0.4f, 0.6f};
  s.meshes.push_back(container);
  s.meshes.push_back(
      quadMesh({3, -3, 0.02f}, {7, -3, 0.02f}, {7, 1, 0.02f}, {3, 1, 0.02f}, kFloor, "puddles"));
  return s;
}

Camera smallCamera() {
  Camera c;
  c.name = "test";
  c.intrinsics = {64, 48, 50.0, 50.0, 32.0, 24.0, 0.1, 100.0};
  c.body_T_camera = cameraLookingForward(Vec3::Zero(), 0, 0);
  return c;
}

RenderOptions rgbOptions(RgbStyle style, std::uint64_t seed) {
  RenderOptions o;
  o.appearance = Appearance::make(style, seed);
  return o;
}

int brightness(const Frame& f, int x, int y) {
  const std::size_t p = 3 * (std::size_t(y) * f.width + x);
  return int(f.rgb[p]) + f.rgb[p + 1] + f.rgb[p + 2];
}

// Camera at (-8, 0, 1) looking along +x, sun straight overhead. Pixel (32, 30) sees the floor at
// about (-0.31, -0.08, 0), under the slab; pixel (32, 27) sees it at about (6.3, -0.14, 0), in sun.
struct ShadowCase {
  Frame with_slab, without_slab;
};

ShadowCase renderShadowCase(bool shadows) {
  RenderOptions o = rgbOptions(RgbStyle::kA, 5);
  o.appearance.sun_direction = Eigen::Vector3f(0, 0, 1);
  o.appearance.shadows = shadows;
  const Pose pose{Vec3(-8, 0, 1), 0.0};
  ShadowCase c;
  for (bool slab : {true, false}) {
    const SceneDescription scene = floorScene(slab);
    const EmbreeScene embree(scene);
    const Renderer renderer(embree, scene);
    renderer.render(smallCamera(), pose.transform(), slab ? c.with_slab : c.without_slab, o);
  }
  return c;
}

TEST(RenderRgb, PointUnderOccluderIsDarker) {
  const ShadowCase on = renderShadowCase(true);
  const std::size_t under = 30 * 64 + 32, sunny = 27 * 64 + 32;
  ASSERT_EQ(on.with_slab.labels[under], kFloor);
  ASSERT_EQ(on.with_slab.labels[sunny], kFloor);
  ASSERT_NEAR(on.with_slab.depth[under], 1.0 / 0.13, 1e-3);  // the floor, not the slab
  // In shadow only the ambient term is left: well below half the sunlit brightness, although
  // the texture differs between the two points by far less.
  EXPECT_LT(2 * brightness(on.with_slab, 32, 30), brightness(on.with_slab, 32, 27));
  // The same floor point without the slab is sunlit; the point in the sun is unchanged.
  EXPECT_LT(2 * brightness(on.with_slab, 32, 30), brightness(on.without_slab, 32, 30));
  EXPECT_EQ(brightness(on.with_slab, 32, 27), brightness(on.without_slab, 32, 27));

  // Shadows off: the slab no longer changes any floor pixel's colour.
  const ShadowCase off = renderShadowCase(false);
  for (std::size_t p = 0; p < off.with_slab.labels.size(); ++p) {
    if (off.with_slab.labels[p] != kFloor) continue;
    for (int c = 0; c < 3; ++c)
      ASSERT_EQ(off.with_slab.rgb[3 * p + c], off.without_slab.rgb[3 * p + c]) << p;
  }
  EXPECT_EQ(brightness(off.with_slab, 32, 30), brightness(on.without_slab, 32, 30));
}

TEST(RenderRgb, SkyGradientForMisses) {
  const SceneDescription scene = baseScene();  // nothing to hit
  const EmbreeScene embree(scene);
  const Renderer renderer(embree, scene);
  RenderOptions o = rgbOptions(RgbStyle::kA, 2);
  o.appearance.sun_direction = Eigen::Vector3f(-0.6f, 0.0f, 0.8f);  // behind the camera
  const Camera cam = smallCamera();
  Frame f;
  renderer.render(cam, Transform::Identity(), f, o);
  const Eigen::Matrix3f rot = f.world_T_camera.linear().cast<float>();
  for (int y = 0; y < 48; ++y)
    for (int x = 0; x < 64; ++x) {
      const std::size_t p = std::size_t(y) * 64 + x;
      ASSERT_EQ(f.labels[p], kSky);
      ASSERT_EQ(f.depth[p], 0.0f);
      const Eigen::Vector3f c =
          skyColour(o.appearance, worldRayDirection(rot, cam.intrinsics, x, y).normalized());
      for (int ch = 0; ch < 3; ++ch)
        ASSERT_EQ(f.rgb[3 * p + ch], encodeGamma(c[ch])) << x << "," << y;
    }
  // Style A: from the horizon (row 23/24) up to row 0 the sky turns from pale to deep blue, so
  // red falls strictly and blue dominates; below the horizon it turns to haze.
  const auto red = [&](int y) { return f.rgb[3 * (std::size_t(y) * 64 + 32)]; };
  const auto blue = [&](int y) { return f.rgb[3 * (std::size_t(y) * 64 + 32) + 2]; };
  for (int y = 0; y < 23; y += 4) EXPECT_LT(red(y), red(y + 4)) << y;
  EXPECT_GT(blue(0), red(0) + 60);
  EXPECT_NE(red(47), red(23));
}

TEST(RenderRgb, SameStyleAndSeedSameBytesOtherwiseDifferent) {
  const SceneDescription scene = dockScene();
  const EmbreeScene embree(scene);
  const Renderer renderer(embree, scene);
  const Pose pose{Vec3(-5, -2, 4), 0.2};
  Frame a1, a2, a_other, b1;
  renderer.render(smallCamera(), pose.transform(), a1, rgbOptions(RgbStyle::kA, 11));
  renderer.render(smallCamera(), pose.transform(), a2, rgbOptions(RgbStyle::kA, 11));
  renderer.render(smallCamera(), pose.transform(), a_other, rgbOptions(RgbStyle::kA, 12));
  renderer.render(smallCamera(), pose.transform(), b1, rgbOptions(RgbStyle::kB, 11));
  EXPECT_EQ(a1.rgb, a2.rgb);
  EXPECT_NE(a1.rgb, a_other.rgb);
  EXPECT_NE(a1.rgb, b1.rgb);
  // The appearance never touches depth or labels.
  EXPECT_EQ(a1.depth, b1.depth);
  EXPECT_EQ(a1.labels, b1.labels);
  Frame plain;
  renderer.render(smallCamera(), pose.transform(), plain, {true, true, false, {}});
  EXPECT_EQ(plain.depth, a1.depth);
  EXPECT_EQ(plain.labels, a1.labels);
  // Every class in view is textured: a class shows more than a few distinct colours.
  for (int cls : {kFloor, kVessel, kWall}) {
    std::set<int> colours;
    for (std::size_t p = 0; p < a1.labels.size(); ++p)
      if (a1.labels[p] == cls)
        colours.insert(a1.rgb[3 * p] << 16 | a1.rgb[3 * p + 1] << 8 | a1.rgb[3 * p + 2]);
    EXPECT_GT(colours.size(), 10u) << "class " << cls;
  }
}

TEST(RenderRgb, StylesDifferInPaletteAndLight) {
  // Averaged over seeds, style B's sun is lower and its floor darker than style A's.
  double elevation_a = 0, elevation_b = 0, floor_a = 0, floor_b = 0;
  for (std::uint64_t seed = 0; seed < 20; ++seed) {
    const Appearance a = Appearance::make(RgbStyle::kA, seed);
    const Appearance b = Appearance::make(RgbStyle::kB, seed);
    EXPECT_NEAR(a.sun_direction.norm(), 1.0f, 1e-5f);
    EXPECT_GT(a.sun_direction.z(), 0.0f);
    EXPECT_GT(b.sun_direction.z(), 0.0f);
    EXPECT_FALSE(a.gradient_noise);
    EXPECT_TRUE(b.gradient_noise);
    elevation_a += std::asin(a.sun_direction.z());
    elevation_b += std::asin(b.sun_direction.z());
    floor_a += a.floor_colour.sum();
    floor_b += b.floor_colour.sum();
  }
  EXPECT_GT(elevation_a, elevation_b);
  EXPECT_GT(floor_a, floor_b);
  EXPECT_NE(Appearance::make(RgbStyle::kA, 1).sun_direction,
            Appearance::make(RgbStyle::kA, 2).sun_direction);
  EXPECT_EQ(Appearance::make(RgbStyle::kB, 7).sun_direction,
            Appearance::make(RgbStyle::kB, 7).sun_direction);
}

TEST(RenderRgb, StyleNames) {
  EXPECT_EQ(parseRgbStyle("A"), RgbStyle::kA);
  EXPECT_EQ(parseRgbStyle("b"), RgbStyle::kB);
  EXPECT_STREQ(rgbStyleName(RgbStyle::kB), "B");
  EXPECT_THROW(parseRgbStyle("C"), std::invalid_argument);
}

TEST(RenderRgb, IndependentOfThreadCount) {
  const SceneDescription scene = dockScene();
  const EmbreeScene embree(scene);
  const Renderer renderer(embree, scene);
  const Rig rig = rigPreset("M3");
  const Pose pose{Vec3(-4, 1, 3), 0.1};
  const RenderOptions o = rgbOptions(RgbStyle::kB, 3);
  std::vector<Frame> parallel, serial;
  renderer.renderRig(rig, pose, parallel, o);
  {
    tbb::global_control one(tbb::global_control::max_allowed_parallelism, 1);
    renderer.renderRig(rig, pose, serial, o);
  }
  ASSERT_EQ(parallel.size(), serial.size());
  for (std::size_t i = 0; i < parallel.size(); ++i) {
    EXPECT_EQ(parallel[i].rgb, serial[i].rgb) << i;
    EXPECT_EQ(parallel[i].depth, serial[i].depth) << i;
    EXPECT_EQ(parallel[i].labels, serial[i].labels) << i;
  }
}

TEST(RenderRgb, WaterMirrorsTheSkyAtGrazingAngles) {
  // The puddle seen from low down reflects the bright horizon: it is brighter than the same
  // puddle seen from straight above, where only its dark body shows.
  const SceneDescription scene = dockScene();
  const EmbreeScene embree(scene);
  const Renderer renderer(embree, scene);
  RenderOptions o = rgbOptions(RgbStyle::kA, 4);
  o.appearance.shadows = false;
  o.appearance.sun_direction = Eigen::Vector3f(-0.6f, 0.0f, 0.8f);
  Camera down = smallCamera();
  down.body_T_camera = cameraLookingForward(Vec3::Zero(), 0, -M_PI / 2);
  Frame low, high;
  // From 0.3 m above the floor just before the puddle (x 3..7), rows 28 and below meet the puddle
  // within 3.2 m, at 5 degrees or less from grazing; the high camera looks straight down at it.
  renderer.render(smallCamera(), Pose{Vec3(2.8, -1, 0.3), 0.0}.transform(), low, o);
  renderer.render(down, Pose{Vec3(5, -1, 10), 0.0}.transform(), high, o);
  int low_puddle = -1, high_puddle = -1;
  for (int y = 24; y < 48 && low_puddle < 0; ++y)
    if (low.labels[std::size_t(y) * 64 + 32] == kFloor && low.depth[std::size_t(y) * 64 + 32] > 0 &&
        low.depth[std::size_t(y) * 64 + 32] < 4.0f)
      low_puddle = brightness(low, 32, y);
  high_puddle = brightness(high, 32, 24);
  ASSERT_GE(low_puddle, 0);
  EXPECT_EQ(high.labels[24 * 64 + 32], kFloor);
  EXPECT_GT(low_puddle, 2 * high_puddle);
}

}  // namespace
}  // namespace nbv
