// Depth, labels and colours of a known scene against closed-form ray casts.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <optional>

#include "render/renderer.h"
#include "render/rig.h"
#include "test_meshes.h"

namespace nbv {
namespace {

constexpr int kWall = 4, kBox = 3, kSky = 1;

using test::boxMesh;

// A wall (the square x = 10, |y| <= 5, |z| <= 3) and a unit box centred at (5, 0, 0).
SceneDescription knownScene() {
  SceneDescription s;
  s.classes = paperClasses();
  s.class_colours = {{0.5f, 0.5f, 0.5f}, {0.2f, 0.4f, 1.0f}, {0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
  TriangleMesh wall;
  wall.class_id = kWall;
  wall.vertices = {{10, -5, -3}, {10, 5, -3}, {10, 5, 3}, {10, -5, 3}};
  wall.triangles = {{0, 2, 1}, {0, 3, 2}};
  wall.colour = s.class_colours[kWall];
  s.meshes.push_back(wall);
  s.meshes.push_back(boxMesh({4.5f, -0.5f, -0.5f}, {5.5f, 0.5f, 0.5f}, kBox));
  return s;
}

struct Expected {
  double depth;  // along the ray parameter with camera-frame z = 1, i.e. z-depth
  int label;
};

// Closed-form cast against the wall and the box grown by `grow` metres.
std::optional<Expected> cast(const Vec3& o, const Vec3& d, double grow) {
  std::optional<Expected> best;
  if (d.x() > 0) {
    const double t = (10 - o.x()) / d.x();
    const Vec3 p = o + t * d;
    if (t > 0 && std::abs(p.y()) <= 5 + grow && std::abs(p.z()) <= 3 + grow) best = {t, kWall};
  }
  double t0 = 0, t1 = std::numeric_limits<double>::infinity();
  const Vec3 lo = Vec3(4.5, -0.5, -0.5).array() - grow, hi = Vec3(5.5, 0.5, 0.5).array() + grow;
  for (int a = 0; a < 3; ++a) {
    if (d[a] == 0) {
      if (o[a] < lo[a] || o[a] > hi[a]) t0 = t1 + 1;
      continue;
    }
    double ta = (lo[a] - o[a]) / d[a], tb = (hi[a] - o[a]) / d[a];
    if (ta > tb) std::swap(ta, tb);
    t0 = std::max(t0, ta);
    t1 = std::min(t1, tb);
  }
  if (t0 <= t1 && (!best || t0 < best->depth)) best = {t0, kBox};
  return best;
}

Camera smallCamera(double min_range = 0.1, double max_range = 20) {
  Camera c;
  c.name = "test";
  c.intrinsics = {64, 48, 50.0, 50.0, 32.0, 24.0, min_range, max_range};
  c.body_T_camera = cameraLookingForward(Vec3::Zero(), 0, 0);
  return c;
}

// Every pixel whose expected result does not change when the geometry grows or shrinks by 1 mm.
void checkAgainstClosedForm(const Pose& pose) {
  const SceneDescription scene = knownScene();
  const EmbreeScene embree(scene);
  const Renderer renderer(embree, scene);
  const Camera cam = smallCamera();
  Frame f;
  renderer.render(cam, pose.transform(), f);
  ASSERT_EQ(f.width, 64);
  ASSERT_EQ(f.height, 48);
  const Transform w = pose.transform() * cam.body_T_camera;
  int hits = 0, misses = 0, boxes = 0;
  for (int y = 0; y < 48; ++y)
    for (int x = 0; x < 64; ++x) {
      const Vec3 d = w.linear() * pixelRay(cam.intrinsics, x, y);
      const auto in = cast(w.translation(), d, -1e-3), out = cast(w.translation(), d, 1e-3);
      if (in.has_value() != out.has_value() || (in && in->label != out->label)) continue;
      const std::size_t p = std::size_t(y) * 64 + x;
      if (!in) {
        EXPECT_EQ(f.labels[p], kSky) << x << "," << y;
        EXPECT_EQ(f.depth[p], 0.0f) << x << "," << y;
        ++misses;
        continue;
      }
      const auto exact = cast(w.translation(), d, 0.0);
      EXPECT_EQ(f.labels[p], exact->label) << x << "," << y;
      EXPECT_NEAR(f.depth[p], exact->depth, 1e-4) << x << "," << y;
      ++hits;
      boxes += exact->label == kBox;
    }
  EXPECT_GT(hits, 500);
  EXPECT_GT(misses, 50);
  EXPECT_GT(boxes, 20);
}

TEST(RenderDepth, FrontoParallelWallAndBox) {
  const SceneDescription scene = knownScene();
  const EmbreeScene embree(scene);
  const Renderer renderer(embree, scene);
  Frame f;
  renderer.render(smallCamera(), Transform::Identity(), f);
  const auto at = [&](int x, int y) { return std::size_t(y) * 64 + x; };
  // Pixel (31, 23) looks almost straight ahead: the box's front face at x = 4.5.
  EXPECT_NEAR(f.depth[at(31, 23)], 4.5, 1e-4);
  EXPECT_EQ(f.labels[at(31, 23)], kBox);
  // Pixel (45, 23): u = 0.27, hits the wall at y = -2.7: the z-depth of a fronto-parallel plane
  // is its distance, 10, at every pixel.
  EXPECT_NEAR(f.depth[at(45, 23)], 10.0, 1e-4);
  EXPECT_EQ(f.labels[at(45, 23)], kWall);
  // Pixel (10, 30) meets the plane x = 10 at (10, 4.3, -1.3), inside the wall; pixel (10, 40) at
  // (10, 4.3, -3.3), below it: sky.
  EXPECT_NEAR(f.depth[at(10, 30)], 10.0, 1e-4);
  EXPECT_EQ(f.labels[at(10, 30)], kWall);
  EXPECT_EQ(f.depth[at(10, 40)], 0.0f);
  EXPECT_EQ(f.labels[at(10, 40)], kSky);
}

TEST(RenderDepth, ClosedFormEveryPixel) {
  checkAgainstClosedForm(Pose{Vec3::Zero(), 0.0});
  // Off-centre and turned: the wall is no longer fronto-parallel, z-depth varies per pixel.
  checkAgainstClosedForm(Pose{Vec3(0, 1, 0.5), 20 * M_PI / 180});
  checkAgainstClosedForm(Pose{Vec3(1, -1, -0.3), -15 * M_PI / 180});
}

TEST(RenderDepth, MissesAreSkyWithNoDepth) {
  const SceneDescription scene = knownScene();
  const EmbreeScene embree(scene);
  const Renderer renderer(embree, scene);
  Frame f;
  // Looking away from everything.
  renderer.render(smallCamera(), Pose{Vec3::Zero(), M_PI}.transform(), f);
  for (std::size_t p = 0; p < f.labels.size(); ++p) {
    ASSERT_EQ(f.labels[p], kSky);
    ASSERT_EQ(f.depth[p], 0.0f);
  }
  // Without a sky class misses have no label, but RGB still shows the sky.
  SceneDescription no_sky = knownScene();
  no_sky.classes.sky = -1;
  const EmbreeScene embree2(no_sky);
  const Renderer renderer2(embree2, no_sky);
  Frame g;
  renderer2.render(smallCamera(), Pose{Vec3::Zero(), M_PI}.transform(), g);
  EXPECT_EQ(g.labels[0], kNoLabel);
  EXPECT_EQ(g.rgb, f.rgb);
}

TEST(RenderDepth, OutOfRangeKeepsLabelDropsDepth) {
  const SceneDescription scene = knownScene();
  const EmbreeScene embree(scene);
  const Renderer renderer(embree, scene);
  const auto at = [](int x, int y) { return std::size_t(y) * 64 + x; };
  Frame f;
  renderer.render(smallCamera(0.1, 8.0), Transform::Identity(), f);  // wall beyond max range
  EXPECT_EQ(f.depth[at(45, 23)], 0.0f);
  EXPECT_EQ(f.labels[at(45, 23)], kWall);
  EXPECT_NEAR(f.depth[at(31, 23)], 4.5, 1e-4);
  renderer.render(smallCamera(5.0, 20.0), Transform::Identity(), f);  // box inside min range
  EXPECT_EQ(f.depth[at(31, 23)], 0.0f);
  EXPECT_EQ(f.labels[at(31, 23)], kBox);
  EXPECT_NEAR(f.depth[at(45, 23)], 10.0, 1e-4);
}

TEST(RenderDepth, OptionsAndDeterminism) {
  const SceneDescription scene = knownScene();
  const EmbreeScene embree(scene);
  const Renderer renderer(embree, scene);
  const Pose pose{Vec3(0, 0.3, 0.2), 0.1};
  Frame a, b;
  renderer.render(smallCamera(), pose.transform(), a);
  renderer.render(smallCamera(), pose.transform(), b);
  EXPECT_EQ(a.depth, b.depth);
  EXPECT_EQ(a.labels, b.labels);
  EXPECT_EQ(a.rgb, b.rgb);
  Frame only_depth;
  renderer.render(smallCamera(), pose.transform(), only_depth, {true, false, false});
  EXPECT_EQ(only_depth.depth, a.depth);
  EXPECT_TRUE(only_depth.labels.empty());
  EXPECT_TRUE(only_depth.rgb.empty());
}

TEST(RenderDepth, RigFramesAtPose) {
  const SceneDescription scene = knownScene();
  const EmbreeScene embree(scene);
  const Renderer renderer(embree, scene);
  const Rig rig = rigPreset("M3");
  const Pose pose{Vec3(0, 0, 0), 0.0};
  std::vector<Frame> frames;
  renderer.renderRig(rig, pose, frames);
  ASSERT_EQ(frames.size(), 3u);
  for (int i = 0; i < 3; ++i) {
    EXPECT_EQ(frames[i].camera_index, i);
    EXPECT_EQ(frames[i].width, 512);
    EXPECT_EQ(frames[i].height, 288);
    EXPECT_TRUE(frames[i].world_T_camera.isApprox(pose.transform() * rig.cameras[i].body_T_camera));
  }
  // The front camera sits at x = 0.15, so the wall's z-depth is 9.85 wherever the box is not:
  // pixel (300, 100) meets it at (10, -2.45, 2.39).
  const Frame& front = frames[0];
  EXPECT_NEAR(front.depth[100 * 512 + 300], 9.85, 1e-4);
  EXPECT_EQ(front.labels[100 * 512 + 300], kWall);
  EXPECT_EQ(front.labels[143 * 512 + 255], kBox);
  EXPECT_NEAR(front.depth[143 * 512 + 255], 4.35, 1e-4);
  // The side cameras see nothing but sky.
  for (int i = 1; i < 3; ++i)
    EXPECT_EQ(std::count(frames[i].labels.begin(), frames[i].labels.end(), kSky), 512 * 288);
}

TEST(RenderDepth, EmptySceneAndBadMeshes) {
  SceneDescription empty = knownScene();
  empty.meshes.clear();
  const EmbreeScene embree(empty);
  const Renderer renderer(embree, empty);
  Frame f;
  renderer.render(smallCamera(), Transform::Identity(), f);
  EXPECT_EQ(std::count(f.labels.begin(), f.labels.end(), kSky), 64 * 48);
  EXPECT_EQ(std::count(f.depth.begin(), f.depth.end(), 0.0f), 64 * 48);

  SceneDescription bad = knownScene();
  bad.meshes[0].triangles.push_back({0, 1, 4});  // the wall has 4 vertices
  EXPECT_THROW(EmbreeScene{bad}, std::invalid_argument);
}

}  // namespace
}  // namespace nbv
