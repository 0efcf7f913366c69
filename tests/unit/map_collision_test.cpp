// MapCollisionChecker on a small map: one scan from the origin voxel toward a wall of occupied
// voxels at x in [4.0, 4.4) frees a pyramid of space in front of the wall; everything else is
// unknown. Voxels are 0.4 m, so centres sit at 0.2 + 0.4 k.
#include "map/map_collision.h"

#include <gtest/gtest.h>
#include <nbv/services.h>

#include <cmath>
#include <vector>

#include "map/semantic_map.h"
#include "map_test_scenes.h"

namespace nbv {
namespace {

class MapCollisionTest : public ::testing::Test {
 protected:
  MapCollisionTest() : map_(config()), checker_(map_) {
    std::vector<Eigen::Vector3f> endpoints;
    for (int iy = 0; iy <= 120; ++iy)
      for (int iz = 0; iz <= 120; ++iz)
        endpoints.emplace_back(4.2f, -3.0f + 0.05f * iy, -3.0f + 0.05f * iz);
    test::insertPoints(map_, Vec3(0.2, 0.2, 0.2), endpoints, float(std::log(0.9 / 0.1)));
  }

  static MapConfig config() {
    MapConfig c;
    c.resolution = 0.4;
    return c;
  }

  static CollisionOptions options(double radius, bool unknown_is_obstacle = true) {
    CollisionOptions o;
    o.radius = radius;
    o.unknown_is_obstacle = unknown_is_obstacle;
    return o;
  }

  SemanticMap map_;
  MapCollisionChecker checker_;
};

TEST_F(MapCollisionTest, SceneIsWhatTheTestAssumes) {
  EXPECT_EQ(map_.state(map_.coder().key(Vec3(4.2, 0.2, 0.2))).occupancy, Occupancy::kOccupied);
  EXPECT_EQ(map_.state(map_.coder().key(Vec3(2.6, 0.2, 0.2))).occupancy, Occupancy::kFree);
  EXPECT_FALSE(map_.state(map_.coder().key(Vec3(-3.0, 0.2, 0.2))).observed);
  EXPECT_FALSE(map_.state(map_.coder().key(Vec3(6.0, 0.2, 0.2))).observed);
}

TEST_F(MapCollisionTest, MarginIsHalfTheVoxelDiagonal) {
  EXPECT_DOUBLE_EQ(checker_.margin(), 0.2 * std::sqrt(3.0));
}

TEST_F(MapCollisionTest, KnownFreeSpaceIsFree) {
  EXPECT_TRUE(checker_.pointFree(Vec3(2.5, 0.2, 0.2), options(0.3)));
  EXPECT_TRUE(checker_.segmentFree(Vec3(2.0, 0.2, 0.2), Vec3(3.0, 0.2, 0.2), options(0.3)));
  EXPECT_TRUE(checker_.segmentFree(Vec3(2.2, -0.3, 0.0), Vec3(3.0, 0.6, 0.5), options(0.3)));
}

TEST_F(MapCollisionTest, SegmentThroughTheWallIsBlocked) {
  // Blocked by the occupied voxels alone, not by the unknown space behind the wall.
  EXPECT_FALSE(checker_.segmentFree(Vec3(3.0, 0.2, 0.2), Vec3(5.0, 0.2, 0.2), options(0.3, false)));
  EXPECT_FALSE(checker_.segmentFree(Vec3(3.0, 0.2, 0.2), Vec3(5.0, 0.2, 0.2), options(0.3)));
  EXPECT_FALSE(checker_.pointFree(Vec3(4.2, 0.2, 0.2), options(0.0, false)));
  // Both ends free with unknown allowed, only the middle of the segment crosses the wall.
  EXPECT_TRUE(checker_.pointFree(Vec3(3.0, 0.2, 0.2), options(0.1, false)));
  EXPECT_TRUE(checker_.pointFree(Vec3(5.4, 0.2, 0.2), options(0.1, false)));
}

TEST_F(MapCollisionTest, SphereTouchingAVoxelBoxIsBlocked) {
  // The wall's box starts at x = 4.0. A sphere reaching x = 4.05 touches it although the nearest
  // wall voxel centre (4.2) is 0.7 m away, more than the radius.
  EXPECT_FALSE(checker_.pointFree(Vec3(3.5, 0.2, 0.2), options(0.55, false)));
  // Well clear of the wall: free.
  EXPECT_TRUE(checker_.pointFree(Vec3(2.6, 0.2, 0.2), options(0.55, false)));
}

TEST_F(MapCollisionTest, UnknownIsBlockedUnlessInsideTheBubble) {
  const Vec3 behind(-3.0, 0.2, 0.2);  // never observed
  EXPECT_FALSE(checker_.pointFree(behind, options(0.6)));
  EXPECT_TRUE(checker_.pointFree(behind, options(0.6, false)));

  CollisionOptions bubble = options(0.6);
  bubble.bubble_centre = behind;
  bubble.bubble_radius = 1.5;  // covers every voxel within 0.6 + 0.35 m of the point
  EXPECT_TRUE(checker_.pointFree(behind, bubble));
  EXPECT_TRUE(checker_.segmentFree(behind, behind + Vec3(0.0, 0.5, 0.0), bubble));
  // Leaving the bubble into unknown space is blocked again.
  EXPECT_FALSE(checker_.segmentFree(behind, behind + Vec3(0.0, -2.0, 0.0), bubble));

  bubble.bubble_radius = 0.5;  // too small to hold the UAV's sphere
  EXPECT_FALSE(checker_.pointFree(behind, bubble));
}

TEST_F(MapCollisionTest, BubbleNeverFreesOccupiedSpace) {
  CollisionOptions bubble = options(0.3);
  bubble.bubble_centre = Vec3(4.2, 0.2, 0.2);
  bubble.bubble_radius = 3.0;
  EXPECT_FALSE(checker_.pointFree(Vec3(4.2, 0.2, 0.2), bubble));
  EXPECT_FALSE(checker_.segmentFree(Vec3(3.0, 0.2, 0.2), Vec3(5.0, 0.2, 0.2), bubble));
}

TEST_F(MapCollisionTest, ZeroLengthSegmentIsThePointTest) {
  for (const Vec3& p : {Vec3(2.5, 0.2, 0.2), Vec3(3.5, 0.2, 0.2), Vec3(-3.0, 0.2, 0.2)})
    EXPECT_EQ(checker_.segmentFree(p, p, options(0.45)), checker_.pointFree(p, options(0.45)));
}

TEST_F(MapCollisionTest, SweptTestIsAtLeastAsStrictAsPointTestsAlongTheSegment) {
  // A free segment must have every point free; random segments near the wall and the edge of the
  // known space give both outcomes, so the implication is exercised, not vacuous.
  Rng rng(7);
  const CollisionOptions o = options(0.35);
  int free_segments = 0, blocked_segments = 0;
  for (int n = 0; n < 200; ++n) {
    const Vec3 a(rng.uniform(2.0, 3.6), rng.uniform(-0.8, 1.2), rng.uniform(-0.8, 1.2));
    const Vec3 b = a + Vec3(rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-1, 1));
    if (!checker_.segmentFree(a, b, o)) {
      ++blocked_segments;
      continue;
    }
    ++free_segments;
    for (int i = 0; i <= 50; ++i) ASSERT_TRUE(checker_.pointFree(a + (b - a) * (i / 50.0), o));
  }
  EXPECT_GT(free_segments, 10);
  EXPECT_GT(blocked_segments, 10);
}

// States are read a map block at a time: a map update must show in the next check, and two
// checkers on one thread (two maps) must not read each other's states.
TEST_F(MapCollisionTest, CachedStatesFollowTheMapRevisionAndTheMap) {
  const Vec3 a(2.0, 0.2, 0.2), b(3.0, 0.2, 0.2);
  ASSERT_TRUE(checker_.segmentFree(a, b, options(0.3)));
  SemanticMap other(config());
  const MapCollisionChecker other_checker(other);
  EXPECT_FALSE(other_checker.segmentFree(a, b, options(0.3)));  // all unknown there
  EXPECT_TRUE(checker_.segmentFree(a, b, options(0.3)));
  // An obstacle on the segment, scanned from the same origin: blocked from now on.
  const std::vector<Eigen::Vector3f> post = {Eigen::Vector3f(2.6f, 0.2f, 0.2f)};
  test::insertPoints(map_, Vec3(0.2, 0.2, 0.2), post, float(std::log(0.9 / 0.1)));
  ASSERT_EQ(map_.state(map_.coder().key(Vec3(2.6, 0.2, 0.2))).occupancy, Occupancy::kOccupied);
  EXPECT_FALSE(checker_.segmentFree(a, b, options(0.3)));
  EXPECT_FALSE(checker_.pointFree(Vec3(2.6, 0.2, 0.2), options(0.0, false)));
}

// The block-wise reads give the per-voxel rule's answer: every voxel state as the map reports it.
TEST_F(MapCollisionTest, PointTestAgreesWithTheMapStatePerVoxel) {
  for (double x = -1.0; x <= 5.6; x += 0.4)
    for (double y = -1.4; y <= 1.8; y += 0.4) {
      const Vec3 c = map_.coder().centre(map_.coder().key(Vec3(x, y, 0.2)));
      const Occupancy occupancy = map_.state(map_.coder().key(c)).occupancy;
      CollisionOptions o = options(0.0);
      // A sphere reaching 1 cm past the margin's inner edge covers this voxel's centre alone.
      o.radius = 0.01 - checker_.margin();
      EXPECT_EQ(checker_.pointFree(c, o), occupancy == Occupancy::kFree) << c.transpose();
      o.unknown_is_obstacle = false;
      EXPECT_EQ(checker_.pointFree(c, o), occupancy != Occupancy::kOccupied) << c.transpose();
    }
}

TEST_F(MapCollisionTest, OutsideTheKeyRangeIsBlocked) {
  EXPECT_FALSE(checker_.pointFree(Vec3(2.0e4, 0.0, 0.0), options(0.3, false)));
  EXPECT_FALSE(
      checker_.segmentFree(Vec3(2.5, 0.2, 0.2), Vec3(2.0e4, 0.2, 0.2), options(0.3, false)));
  EXPECT_FALSE(checker_.pointFree(Vec3(NAN, 0.0, 0.0), options(0.3, false)));
}

}  // namespace
}  // namespace nbv
