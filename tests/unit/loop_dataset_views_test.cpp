// Dataset viewpoints on scenes/ci_dock: count and split, free for the UAV sphere, inside the
// workspace, route yaws facing the vessel, the inside-a-solid test, determinism; and the small
// helpers of the dataset writer.
#include <gtest/gtest.h>

#include <cmath>

#include "loop/dataset_views.h"
#include "loop/dataset_writer.h"
#include "scene/bullet_world.h"
#include "scene/embree_scene.h"
#include "scene/scene.h"

namespace nbv {
namespace {

constexpr double kRadius = 0.5;

struct CiDock {
  SceneDescription scene = loadScene(std::string(NBV_SOURCE_DIR) + "/scenes/ci_dock/scene.yaml");
  BulletWorld referee{scene};
  EmbreeScene embree{scene};
  PoseChecker checker{scene, referee, embree, kRadius};
};

CiDock& dock() {
  static CiDock d;
  return d;
}

bool samePoses(const std::vector<DatasetView>& a, const std::vector<DatasetView>& b) {
  if (a.size() != b.size()) return false;
  for (std::size_t i = 0; i < a.size(); ++i)
    if (a[i].pose.position != b[i].pose.position || a[i].pose.yaw != b[i].pose.yaw ||
        a[i].on_route != b[i].on_route)
      return false;
  return true;
}

TEST(DatasetViews, HalfRouteHalfRandomAllFreeAndInsideTheWorkspace) {
  const auto views = sampleDatasetViews(dock().scene, dock().checker, {21, 7, 3});
  ASSERT_EQ(views.size(), 21u);
  int route = 0;
  for (const auto& v : views) {
    route += v.on_route;
    EXPECT_TRUE(dock().scene.workspace.contains(v.pose.position)) << v.pose.position.transpose();
    EXPECT_FALSE(dock().referee.overlaps(v.pose.position, kRadius)) << v.pose.position.transpose();
    EXPECT_FALSE(dock().checker.insideSolid(v.pose.position)) << v.pose.position.transpose();
  }
  EXPECT_EQ(route, 11) << "21 views: 11 on the route, 10 random";
  for (int i = 0; i < 11; ++i) EXPECT_TRUE(views[i].on_route) << i;
}

TEST(DatasetViews, RouteFliesAtThreeHeightsAndLooksAtTheVessel) {
  const auto views = sampleDatasetViews(dock().scene, dock().checker, {12, 1, 3});
  const Bounds vessel = vesselBounds(dock().scene).value();
  std::vector<double> heights;
  for (const auto& v : views) {
    if (!v.on_route) continue;
    if (std::find(heights.begin(), heights.end(), v.pose.position.z()) == heights.end())
      heights.push_back(v.pose.position.z());
    // The heading ray, in the plane, must cross the vessel's footprint.
    const Eigen::Vector2d p = v.pose.position.head<2>();
    const Eigen::Vector2d d(std::cos(v.pose.yaw), std::sin(v.pose.yaw));
    double t_in = 0.0, t_out = 1e9;
    for (int a = 0; a < 2; ++a) {
      const double t0 = (vessel.min[a] - p[a]) / d[a], t1 = (vessel.max[a] - p[a]) / d[a];
      t_in = std::max(t_in, std::min(t0, t1));
      t_out = std::min(t_out, std::max(t0, t1));
    }
    EXPECT_LE(t_in, t_out) << "route view at " << v.pose.position.transpose() << " looks away";
  }
  EXPECT_EQ(heights.size(), 3u);
}

TEST(DatasetViews, SameSeedSamePosesOtherSeedOtherRandomPoses) {
  const auto a = sampleDatasetViews(dock().scene, dock().checker, {10, 3, 3});
  const auto b = sampleDatasetViews(dock().scene, dock().checker, {10, 3, 3});
  const auto c = sampleDatasetViews(dock().scene, dock().checker, {10, 4, 3});
  EXPECT_TRUE(samePoses(a, b));
  EXPECT_FALSE(samePoses(a, c));
  EXPECT_EQ(a[0].pose.position, c[0].pose.position) << "the route does not depend on the seed";
}

TEST(DatasetViews, InsideSolidTellsTheContainerFromTheOpenDock) {
  // The container spans [22.45, 28.53] x [-5.15, -2.67] x [0.1, 2.69]; the start pose is open air.
  EXPECT_TRUE(dock().checker.insideSolid(Vec3(25.5, -3.9, 1.4)));
  EXPECT_FALSE(dock().checker.insideSolid(dock().scene.start.position));
  EXPECT_FALSE(dock().referee.overlaps(Vec3(25.5, -3.9, 1.4), 0.5))
      << "the referee alone cannot see a sphere inside a box";
}

TEST(DatasetViews, VesselBoundsCoverTheVesselMesh) {
  const Bounds b = vesselBounds(dock().scene).value();
  EXPECT_NEAR(b.min.x(), 5.35, 0.01);
  EXPECT_NEAR(b.max.x(), 21.56, 0.01);
  EXPECT_NEAR(b.max.z(), 4.6, 0.01);
}

TEST(DatasetViews, QuantizedPosesAreMillimetresAndHundredthsOfADegree) {
  Pose p;
  p.position = Vec3(1.23449, -0.0004, 2.0006);
  p.yaw = 3.0 * M_PI / 2.0;  // 270 deg = -90 deg
  const Pose q = quantizePose(p);
  EXPECT_DOUBLE_EQ(q.position.x(), 1.234);
  EXPECT_DOUBLE_EQ(q.position.y(), 0.0);
  EXPECT_DOUBLE_EQ(q.position.z(), 2.001);
  EXPECT_DOUBLE_EQ(q.yaw, -90.0 * M_PI / 180.0);
}

TEST(DatasetViews, RejectsZeroViews) {
  EXPECT_THROW(sampleDatasetViews(dock().scene, dock().checker, {0, 1, 3}), std::invalid_argument);
}

TEST(DatasetWriter, NamesAndCounts) {
  EXPECT_EQ(imageStem(12, "front"), "000012_front");
  EXPECT_EQ(pixelColumn("Harbor wall"), "px_Harbor_wall");
  Frame f;
  f.width = 3;
  f.height = 2;
  f.labels = {0, 1, 1, 4, kNoLabel, 1};
  const auto n = labelCounts(f, 5);
  EXPECT_EQ(n, (std::vector<std::size_t>{1, 3, 0, 0, 1}));
}

TEST(DatasetWriter, PaletteIsTheClassColourInBytes) {
  SceneDescription s;
  s.class_colours = {Eigen::Vector3f(0.0f, 0.5f, 1.0f), Eigen::Vector3f(2.0f, -1.0f, 0.2f)};
  const auto p = classPalette(s);
  ASSERT_EQ(p.size(), 2u);
  EXPECT_EQ(p[0], (std::array<int, 3>{0, 128, 255}));
  EXPECT_EQ(p[1], (std::array<int, 3>{255, 0, 51}));
}

}  // namespace
}  // namespace nbv
