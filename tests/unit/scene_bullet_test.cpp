// The Bullet referee: sphere sweeps and overlaps against static triangle meshes.
#include <gtest/gtest.h>

#include "scene/bullet_world.h"

namespace nbv {
namespace {

// One wall: the square x = 5, |y| <= 5, |z| <= 5, as two triangles.
SceneDescription wallScene() {
  SceneDescription s;
  s.classes.names = {"Unknown", "Harbor wall"};
  TriangleMesh wall;
  wall.name = "wall";
  wall.class_id = 1;
  wall.vertices = {{5, -5, -5}, {5, 5, -5}, {5, 5, 5}, {5, -5, 5}};
  wall.triangles = {{0, 1, 2}, {0, 2, 3}};
  s.meshes.push_back(wall);
  return s;
}

TEST(SceneBullet, SweepThroughWallHits) {
  const BulletWorld world(wallScene());
  EXPECT_TRUE(world.sweepHits(Vec3(0, 0, 0), Vec3(10, 0, 0), 0.5));
  EXPECT_TRUE(world.sweepHits(Vec3(10, 1, 1), Vec3(0, -1, 2), 0.1));  // from the back side
  // Stopping short of the wall by more than the radius does not hit; by less does.
  EXPECT_FALSE(world.sweepHits(Vec3(0, 0, 0), Vec3(4.4, 0, 0), 0.5));
  EXPECT_TRUE(world.sweepHits(Vec3(0, 0, 0), Vec3(4.6, 0, 0), 0.5));
}

TEST(SceneBullet, SweepParallelToWall) {
  const BulletWorld world(wallScene());
  // 0.6 m from the wall plane with radius 0.5: clear; 0.4 m: touching all along.
  EXPECT_FALSE(world.sweepHits(Vec3(4.4, -3, 0), Vec3(4.4, 3, 0), 0.5));
  EXPECT_FALSE(world.sweepHits(Vec3(5.6, -3, 1), Vec3(5.6, 3, -1), 0.5));
  EXPECT_TRUE(world.sweepHits(Vec3(4.6, -3, 0), Vec3(4.6, 3, 0), 0.5));
  // Passing beside the wall's edge (y > 5 + radius) through its plane: clear.
  EXPECT_FALSE(world.sweepHits(Vec3(0, 5.6, 0), Vec3(10, 5.6, 0), 0.5));
  EXPECT_TRUE(world.sweepHits(Vec3(0, 5.4, 0), Vec3(10, 5.4, 0), 0.5));
}

TEST(SceneBullet, ZeroLengthSweepIsOverlap) {
  const BulletWorld world(wallScene());
  EXPECT_TRUE(world.sweepHits(Vec3(4.6, 0, 0), Vec3(4.6, 0, 0), 0.5));
  EXPECT_FALSE(world.sweepHits(Vec3(4.4, 0, 0), Vec3(4.4, 0, 0), 0.5));
}

TEST(SceneBullet, Overlaps) {
  const BulletWorld world(wallScene());
  EXPECT_TRUE(world.overlaps(Vec3(4.55, 0, 0), 0.5));
  EXPECT_TRUE(world.overlaps(Vec3(5.45, 2, 2), 0.5));
  EXPECT_FALSE(world.overlaps(Vec3(4.45, 0, 0), 0.5));
  EXPECT_FALSE(world.overlaps(Vec3(5.55, 0, 0), 0.5));
  // Near a corner: distance to the corner point (5, 5, 5) decides.
  EXPECT_FALSE(world.overlaps(Vec3(5.3, 5.3, 5.3), 0.5));    // 0.52 m away
  EXPECT_TRUE(world.overlaps(Vec3(5.25, 5.25, 5.25), 0.5));  // 0.433 m away
}

TEST(SceneBullet, EmptySceneNeverHits) {
  SceneDescription s;
  const BulletWorld world(s);
  EXPECT_FALSE(world.sweepHits(Vec3(0, 0, 0), Vec3(10, 0, 0), 1.0));
  EXPECT_FALSE(world.overlaps(Vec3(0, 0, 0), 1.0));
}

TEST(SceneBullet, CiDockStartIsClear) {
  const auto scene = loadScene(std::string(NBV_SOURCE_DIR) + "/scenes/ci_dock/scene.yaml");
  const BulletWorld world(scene);
  // The generator guarantees 2 m of clearance around the start.
  EXPECT_FALSE(world.overlaps(scene.start.position, 1.9));
  EXPECT_TRUE(world.overlaps(scene.start.position, 2.5));  // the floor is 2.4 m below
  // Flying down to the floor collides.
  EXPECT_TRUE(world.sweepHits(scene.start.position, Vec3(2.5, 0, -1), 0.3));
}

}  // namespace
}  // namespace nbv
