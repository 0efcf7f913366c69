// The panorama (fast) gain evaluator against the reference (nbvplanner-style) evaluator on small
// maps: same visible voxels up to the ray sampling, same gains within a few percent, the same best
// yaw, and no stale values after the map changes.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <vector>

#include "map/grid_view_gain.h"
#include "gain_map_fixture.h"
#include "map_test_scenes.h"
#include "map/panorama_view_gain.h"
#include "map/reference_view_gain.h"
#include "map/semantic_map.h"
#include "plugins/gains/bircher/bircher_gain.h"
#include "plugins/gains/entropy/entropy_gain.h"

namespace nbv {
namespace {

constexpr double kRange = 4.0;

using test::yawSet;

Rig rig3(double offset) { return test::rig3(offset, kRange); }

Bounds workspace() { return Bounds{Vec3(-6, -6, -2), Vec3(6, 6, 2)}; }

class PanoramaGainTest : public test::GainMapFixture {
 protected:
  // Occupied wall at x = 2.2 and a pillar at (-1.5, 1.5), scanned from the origin so the space in
  // front of them is known free and the space behind them unknown.
  void buildScene() {
    insert(Vec3(0.05, 0.02, 0.03), test::wallAndPillar());
  }
};

TEST_F(PanoramaGainTest, EmptyMapSeesTheSameVoxelsAsTheReference) {
  const Rig rig = rig3(0.0);
  const PanoramaViewGain fast(map_, rig, bircher_, workspace());
  const ReferenceViewGain reference(map_, rig, bircher_, workspace());
  for (double yaw : {0.0, 0.7, -2.4}) {
    std::vector<VoxelKey> a, b;
    fast.visibleVoxels(Vec3(0.13, 0.27, 0.31), yaw, {}, a);
    reference.visibleVoxels(Vec3(0.13, 0.27, 0.31), yaw, {}, b);
    ASSERT_GT(b.size(), 500u);
    std::vector<VoxelKey> missing;
    std::set_difference(
        b.begin(), b.end(), a.begin(), a.end(), std::back_inserter(missing),
        [](const VoxelKey& x, const VoxelKey& y) { return x.packed() < y.packed(); });
    // The fast set is a subset of the reference's (same centre test) and misses at most a few
    // voxels no panorama ray happens to cross.
    EXPECT_LE(a.size(), b.size());
    EXPECT_LE(double(missing.size()), 0.01 * double(b.size())) << "yaw " << yaw;
  }
}

TEST_F(PanoramaGainTest, GainsAndBestYawAgreeWithOcclusion) {
  buildScene();
  const Rig rig = rig3(0.1);
  const std::vector<double> yaws = yawSet(8);
  std::vector<double> errors;
  for (const GainFunction* gain :
       {static_cast<const GainFunction*>(&bircher_), static_cast<const GainFunction*>(&entropy_)}) {
    const PanoramaViewGain fast(map_, rig, *gain, workspace());
    const ReferenceViewGain reference(map_, rig, *gain, workspace());
    for (const Vec3& p : {Vec3(0.13, 0.27, 0.31), Vec3(-0.5, -1.0, 0.0), Vec3(1.0, 1.0, -0.5)}) {
      std::vector<double> g_fast(yaws.size()), g_ref(yaws.size());
      fast.evaluate(p, yaws, g_fast, {});
      reference.evaluate(p, yaws, g_ref, {});
      for (std::size_t i = 0; i < yaws.size(); ++i) {
        ASSERT_GT(g_ref[i], 0.0);
        // Occlusion edges are where the two differ: rays from the body centre graze what lines
        // from each camera to voxel centres miss.
        EXPECT_NEAR(g_fast[i] / g_ref[i], 1.0, 0.1)
            << "position " << p.transpose() << " yaw " << yaws[i];
        errors.push_back(std::abs(g_fast[i] / g_ref[i] - 1.0));
      }
      const auto best = [](const std::vector<double>& g) {
        return std::max_element(g.begin(), g.end()) - g.begin();
      };
      EXPECT_EQ(best(g_fast), best(g_ref)) << "position " << p.transpose();
    }
  }
  std::nth_element(errors.begin(), errors.begin() + errors.size() / 2, errors.end());
  EXPECT_LE(errors[errors.size() / 2], 0.05) << "median relative error";
}

TEST_F(PanoramaGainTest, OccludedVoxelsDoNotCount) {
  buildScene();
  const Rig rig = rig3(0.0);
  const PanoramaViewGain fast(map_, rig, bircher_, workspace());
  std::vector<VoxelKey> keys;
  fast.visibleVoxels(Vec3(0.13, 0.27, 0.31), 0.0, {}, keys);
  for (const VoxelKey& k : keys) {
    const Vec3 c = map_.coder().centre(k);
    // Straight behind the wall (x > 2.4, |y| < 1, |z| < 0.8 as seen from near the origin).
    EXPECT_FALSE(c.x() > 2.8 && std::abs(c.y()) < 0.8 && std::abs(c.z()) < 0.6)
        << "sees through the wall at " << c.transpose();
  }
}

TEST_F(PanoramaGainTest, SingleYawAndRepeatedCallsMatchTheBatch) {
  buildScene();
  const PanoramaViewGain fast(map_, rig3(0.1), entropy_, workspace());
  const std::vector<double> yaws = yawSet(6);
  std::vector<double> batch(yaws.size()), again(yaws.size());
  fast.evaluate(Vec3(-0.5, 0.5, 0.2), yaws, batch, {});
  fast.evaluate(Vec3(-0.5, 0.5, 0.2), yaws, again, {});
  EXPECT_EQ(batch, again);
  for (std::size_t i = 0; i < yaws.size(); ++i) {
    double g = 0.0;
    fast.evaluate(Vec3(-0.5, 0.5, 0.2), std::span<const double>(&yaws[i], 1),
                  std::span<double>(&g, 1), {});
    EXPECT_DOUBLE_EQ(g, batch[i]);
  }
}

TEST_F(PanoramaGainTest, CacheFollowsTheMapRevision) {
  const Rig rig = rig3(0.0);
  const PanoramaViewGain fast(map_, rig, bircher_, workspace());
  const ReferenceViewGain reference(map_, rig, bircher_, workspace());
  const std::vector<double> yaws = yawSet(4);
  std::vector<double> before(4), after(4), ref(4);
  fast.evaluate(Vec3(0.13, 0.27, 0.31), yaws, before, {});
  buildScene();  // the map changes: much of the view becomes known free
  fast.evaluate(Vec3(0.13, 0.27, 0.31), yaws, after, {});
  reference.evaluate(Vec3(0.13, 0.27, 0.31), yaws, ref, {});
  for (std::size_t i = 0; i < 4; ++i) {
    EXPECT_LT(after[i], before[i]);
    EXPECT_NEAR(after[i] / ref[i], 1.0, 0.05);
  }
}

TEST_F(PanoramaGainTest, RangeOptionCapsTheView) {
  const PanoramaViewGain fast(map_, rig3(0.0), bircher_, workspace());
  const ReferenceViewGain reference(map_, rig3(0.0), bircher_, workspace());
  ViewGainOptions near;
  near.max_range = 2.0;
  const double yaw[1] = {0.3};
  double a = 0, b = 0, full = 0;
  fast.evaluate(Vec3::Zero(), yaw, std::span<double>(&a, 1), near);
  reference.evaluate(Vec3::Zero(), yaw, std::span<double>(&b, 1), near);
  fast.evaluate(Vec3::Zero(), yaw, std::span<double>(&full, 1), {});
  EXPECT_NEAR(a / b, 1.0, 0.02);
  EXPECT_LT(a, 0.3 * full);
}

TEST_F(PanoramaGainTest, GridEvaluatorAgreesWithTheReference) {
  buildScene();
  const Rig rig = rig3(0.1);
  const std::vector<double> yaws = yawSet(8);
  std::vector<double> errors;
  for (const GainFunction* gain :
       {static_cast<const GainFunction*>(&bircher_), static_cast<const GainFunction*>(&entropy_)}) {
    const GridViewGain fast(map_, rig, *gain, workspace());
    const ReferenceViewGain reference(map_, rig, *gain, workspace());
    for (const Vec3& p : {Vec3(0.13, 0.27, 0.31), Vec3(-0.5, -1.0, 0.0), Vec3(1.0, 1.0, -0.5)}) {
      std::vector<double> g_fast(yaws.size()), g_ref(yaws.size()), single(1);
      fast.evaluate(p, yaws, g_fast, {});
      reference.evaluate(p, yaws, g_ref, {});
      for (std::size_t i = 0; i < yaws.size(); ++i) {
        ASSERT_GT(g_ref[i], 0.0);
        EXPECT_NEAR(g_fast[i] / g_ref[i], 1.0, 0.1)
            << "position " << p.transpose() << " yaw " << yaws[i];
        errors.push_back(std::abs(g_fast[i] / g_ref[i] - 1.0));
        fast.evaluate(p, std::span<const double>(&yaws[i], 1), single, {});
        EXPECT_DOUBLE_EQ(single[0], g_fast[i]) << "one yaw at a time gives the batch's value";
      }
      const auto best = [](const std::vector<double>& g) {
        return std::max_element(g.begin(), g.end()) - g.begin();
      };
      EXPECT_EQ(best(g_fast), best(g_ref)) << "position " << p.transpose();
    }
  }
  std::nth_element(errors.begin(), errors.begin() + errors.size() / 2, errors.end());
  EXPECT_LE(errors[errors.size() / 2], 0.05) << "median relative error";
}

TEST_F(PanoramaGainTest, GridEmptyMapMatchesTheReferenceExactly) {
  const Rig rig = rig3(0.0);
  const GridViewGain fast(map_, rig, bircher_, workspace());
  const ReferenceViewGain reference(map_, rig, bircher_, workspace());
  std::vector<VoxelKey> a, b;
  fast.visibleVoxels(Vec3(0.13, 0.27, 0.31), 0.7, {}, a);
  reference.visibleVoxels(Vec3(0.13, 0.27, 0.31), 0.7, {}, b);
  ASSERT_GT(b.size(), 500u);
  EXPECT_EQ(a, b);  // nothing occludes, the frustum tests are the same
}

TEST_F(PanoramaGainTest, GridCacheFollowsTheMapRevision) {
  const Rig rig = rig3(0.0);
  const GridViewGain fast(map_, rig, bircher_, workspace());
  const ReferenceViewGain reference(map_, rig, bircher_, workspace());
  const std::vector<double> yaws = yawSet(4);
  std::vector<double> before(4), after(4), ref(4);
  fast.evaluate(Vec3(0.13, 0.27, 0.31), yaws, before, {});
  buildScene();
  fast.evaluate(Vec3(0.13, 0.27, 0.31), yaws, after, {});
  reference.evaluate(Vec3(0.13, 0.27, 0.31), yaws, ref, {});
  for (std::size_t i = 0; i < 4; ++i) {
    EXPECT_LT(after[i], before[i]);
    EXPECT_NEAR(after[i] / ref[i], 1.0, 0.1);
  }
}

}  // namespace
}  // namespace nbv
