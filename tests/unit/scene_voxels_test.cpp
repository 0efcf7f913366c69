// Ground-truth surface voxels: exact sets for axis-aligned squares, and agreement with KeyCoder
// for points sampled on arbitrary triangles.
#include <gtest/gtest.h>
#include <nbv/services.h>

#include <algorithm>
#include <cmath>
#include <set>

#include "scene/surface_voxels.h"

namespace nbv {
namespace {

constexpr int kO = KeyCoder::kMaxValue;  // key of the voxel [0, resolution)

TriangleMesh square(float x0, float x1, float y0, float y1, float z, int class_id) {
  TriangleMesh m;
  m.class_id = class_id;
  m.vertices = {{x0, y0, z}, {x1, y0, z}, {x1, y1, z}, {x0, y1, z}};
  m.triangles = {{0, 1, 2}, {0, 2, 3}};
  return m;
}

SceneDescription sceneOf(std::vector<TriangleMesh> meshes, int classes = 3) {
  SceneDescription s;
  for (int i = 0; i < classes; ++i) s.classes.names.push_back(std::to_string(i));
  s.meshes = std::move(meshes);
  return s;
}

Bounds everywhere() { return {Vec3::Constant(-100), Vec3::Constant(100)}; }

std::vector<VoxelKey> grid(int x0, int x1, int y0, int y1, int z) {
  std::vector<VoxelKey> keys;
  for (int x = x0; x <= x1; ++x)
    for (int y = y0; y <= y1; ++y) {
      VoxelKey k;
      k.k[0] = std::uint16_t(kO + x), k.k[1] = std::uint16_t(kO + y),
      k.k[2] = std::uint16_t(kO + z);
      keys.push_back(k);
    }
  std::sort(keys.begin(), keys.end(), [](auto a, auto b) { return a.packed() < b.packed(); });
  return keys;
}

TEST(SceneVoxels, SquareInsideVoxelLayer) {
  // [0.1, 1.9]^2 at z = 0.2 with 0.4 m voxels: columns 0..4 on x and y, layer 0.
  const auto s = sceneOf({square(0.1f, 1.9f, 0.1f, 1.9f, 0.2f, 1)});
  const auto v = computeSurfaceVoxels(s, KeyCoder(0.4), everywhere());
  ASSERT_EQ(v.per_class.size(), 3u);
  EXPECT_TRUE(v.per_class[0].empty());
  EXPECT_EQ(v.per_class[1], grid(0, 4, 0, 4, 0));
  EXPECT_TRUE(v.per_class[2].empty());
  EXPECT_EQ(v.total(), 25u);
}

TEST(SceneVoxels, FacesOnVoxelBoundariesBelongToTheVoxelAbove) {
  // [-1, 1]^2 at z = 0 with 0.5 m voxels (all exact in float): boundaries everywhere. Voxels are
  // half-open, as in KeyCoder::key: the plane z = 0 is in layer 0 only, x = 1 is in column 2.
  const auto s = sceneOf({square(-1.0f, 1.0f, -1.0f, 1.0f, 0.0f, 0)});
  const KeyCoder coder(0.5);
  const auto v = computeSurfaceVoxels(s, coder, everywhere());
  EXPECT_EQ(v.per_class[0], grid(-2, 2, -2, 2, 0));
  EXPECT_EQ(coder.key(Vec3(1, 1, 0)).k[0], kO + 2);
}

TEST(SceneVoxels, BoundsKeepVoxelsWithCentreInside) {
  const auto s = sceneOf({square(0.1f, 1.9f, 0.1f, 1.9f, 0.2f, 2)});
  // Centres at 0.2, 0.6, 1.0, ... on x: max 0.9 keeps columns 0 and 1; y min 1.1 keeps 3, 4.
  const Bounds b{Vec3(-1, 1.1, -1), Vec3(0.9, 5, 1)};
  const auto v = computeSurfaceVoxels(s, KeyCoder(0.4), b);
  EXPECT_EQ(v.per_class[2], grid(0, 1, 3, 4, 0));
  // A layer whose centre (0.2) is above the bounds' top disappears.
  const Bounds low{Vec3(-5, -5, -5), Vec3(5, 5, 0.1)};
  EXPECT_EQ(computeSurfaceVoxels(s, KeyCoder(0.4), low).total(), 0u);
}

TEST(SceneVoxels, SharedVoxelListedUnderBothClasses) {
  const auto s =
      sceneOf({square(0.1f, 0.3f, 0.1f, 0.3f, 0.1f, 0), square(0.1f, 0.3f, 0.1f, 0.3f, 0.3f, 2),
               square(0.1f, 0.3f, 0.1f, 0.3f, 0.2f, 2)});  // duplicate voxel
  const auto v = computeSurfaceVoxels(s, KeyCoder(0.4), everywhere());
  EXPECT_EQ(v.per_class[0], grid(0, 0, 0, 0, 0));
  EXPECT_EQ(v.per_class[2], grid(0, 0, 0, 0, 0));
  EXPECT_EQ(v.total(), 2u);
}

// A right triangle whose hypotenuse runs diagonally past the corner of voxel (1, 1): only the
// cross-product axes of the separating axis test can tell that it misses that voxel.
std::set<std::pair<int, int>> diagonalVoxels(float leg) {
  TriangleMesh m;
  m.class_id = 0;
  m.vertices = {{0.05f, 0.05f, 0.05f}, {0.05f + leg, 0.05f, 0.05f}, {0.05f, 0.05f + leg, 0.05f}};
  m.triangles = {{0, 1, 2}};
  const auto v = computeSurfaceVoxels(sceneOf({m}), KeyCoder(0.5), everywhere());
  std::set<std::pair<int, int>> got;
  for (const auto& k : v.per_class[0]) {
    EXPECT_EQ(k.k[2], kO);
    got.insert({k.k[0] - kO, k.k[1] - kO});
  }
  return got;
}

TEST(SceneVoxels, DiagonalTriangleExact) {
  // Hypotenuse x + y = 0.95 m: misses (1, 1), whose nearest corner has x + y = 1 m.
  EXPECT_EQ(diagonalVoxels(0.85f), (std::set<std::pair<int, int>>{{0, 0}, {1, 0}, {0, 1}}));
  // x + y = 1.03 m: cuts the corner of (1, 1).
  EXPECT_EQ(diagonalVoxels(0.93f), (std::set<std::pair<int, int>>{{0, 0}, {1, 0}, {0, 1}, {1, 1}}));
}

TEST(SceneVoxels, ContainsTheVoxelOfEverySurfacePoint) {
  Rng rng(42);
  TriangleMesh m;
  m.class_id = 1;
  for (int t = 0; t < 40; ++t) {
    const int base = int(m.vertices.size());
    for (int i = 0; i < 3; ++i)
      m.vertices.emplace_back(float(rng.uniform(-3, 3)), float(rng.uniform(-3, 3)),
                              float(rng.uniform(-3, 3)));
    m.triangles.emplace_back(base, base + 1, base + 2);
  }
  const KeyCoder coder(0.4);
  const auto v = computeSurfaceVoxels(sceneOf({m}), coder, everywhere());
  std::set<std::uint64_t> set;
  for (const auto& k : v.per_class[1]) set.insert(k.packed());
  EXPECT_EQ(set.size(), v.per_class[1].size());  // unique
  EXPECT_TRUE(std::is_sorted(v.per_class[1].begin(), v.per_class[1].end(),
                             [](auto a, auto b) { return a.packed() < b.packed(); }));
  std::size_t samples = 0;
  for (const auto& t : m.triangles) {
    const Vec3 a = m.vertices[t[0]].cast<double>(), b = m.vertices[t[1]].cast<double>(),
               c = m.vertices[t[2]].cast<double>();
    for (int i = 0; i <= 60; ++i)
      for (int j = 0; i + j <= 60; ++j) {
        // Stay strictly inside so float rounding of the vertices cannot push a point out.
        const double u = (i + 0.01) / 60.05, w = (j + 0.01) / 60.05;
        const Vec3 p = a + u * (b - a) + w * (c - a);
        ASSERT_TRUE(set.count(coder.key(p).packed())) << p.transpose();
        ++samples;
      }
  }
  EXPECT_GT(samples, 70000u);
  // Every listed voxel is near its triangle set: the set is not just "everything".
  EXPECT_LT(v.per_class[1].size(), 40u * 400u);
}

TEST(SceneVoxels, CiDockHasSurfaceForEverySolidClass) {
  const auto scene = loadScene(std::string(NBV_SOURCE_DIR) + "/scenes/ci_dock/scene.yaml");
  const auto v = computeSurfaceVoxels(scene, KeyCoder(0.4), scene.workspace);
  ASSERT_EQ(v.per_class.size(), 5u);
  EXPECT_TRUE(v.per_class[1].empty());   // sky
  EXPECT_FALSE(v.per_class[3].empty());  // vessel
  // The floor (z = 0.1) and the walls lie outside the workspace, whose margins are 1 m.
  EXPECT_TRUE(v.per_class[2].empty());
  EXPECT_TRUE(v.per_class[4].empty());
  // The scene's assessment bounds take in the floor's top layer and the walls' inner faces.
  const auto inside = computeSurfaceVoxels(scene, KeyCoder(0.4), scene.assessment);
  for (int c : {0, 2, 3, 4}) EXPECT_FALSE(inside.per_class[c].empty()) << c;
  for (const auto& k : inside.per_class[2]) EXPECT_EQ(k.k[2], kO);  // z in [0, 0.4)
  const auto all = computeSurfaceVoxels(scene, KeyCoder(0.4), {Vec3(-1, -7, -1), Vec3(31, 7, 7)});
  EXPECT_FALSE(all.per_class[2].empty());
  EXPECT_FALSE(all.per_class[4].empty());
  // Floor top at z = 0.1 lies in layer 0; the slab's sides reach down into layers -1 and -2.
  std::set<int> layers;
  for (const auto& k : all.per_class[2]) layers.insert(int(k.k[2]) - kO);
  EXPECT_EQ(layers, (std::set<int>{-2, -1, 0}));
}

}  // namespace
}  // namespace nbv
