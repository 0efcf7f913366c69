// The grid (fast, default) gain evaluator against the reference (nbvplanner-style) evaluator on
// small maps: with cameras at the body centre and exact visibility decisions the two see exactly
// the same voxels, occlusion included; the default thresholds stay within a small error; cached
// values follow the map revision; results do not depend on call order or batching.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <initializer_list>
#include <numbers>
#include <span>
#include <stdexcept>
#include <thread>
#include <vector>

#include "gain_map_fixture.h"
#include "map/grid_view_gain.h"
#include "map/map_collision.h"
#include "map/panorama_view_gain.h"
#include "map/reference_view_gain.h"
#include "map/semantic_map.h"
#include "map/view_gain.h"
#include "map_test_scenes.h"
#include "plugins/gains/bircher/bircher_gain.h"
#include "plugins/gains/entropy/entropy_gain.h"
#include "plugins/planners/rrt_nbv/rrt_explorer.h"

namespace nbv {
namespace {

constexpr double kRange = 4.0;

using test::bodyCamera;
using test::yawSet;

Camera camera(const std::string& name, double azimuth, const Vec3& offset, double pitch = 0.0) {
  return bodyCamera(name, test::smallIntrinsics(kRange), azimuth, offset, pitch);
}

// Front, left, right and a camera pitched down, all at the body centre unless `offset` > 0.
Rig rig4(double offset) {
  Rig rig;
  rig.name = "custom";
  const double q = std::numbers::pi / 2;
  rig.cameras = {camera("front", 0.0, Vec3(offset, 0, 0)), camera("left", q, Vec3(0, offset, 0)),
                 camera("right", -q, Vec3(0, -offset, 0)),
                 camera("down", 0.0, Vec3(0, 0, -offset), -1.2)};
  return rig;
}

Bounds workspace() { return Bounds{Vec3(-6, -6, -2), Vec3(6, 6, 2)}; }

const GridVisibility kExact = GridVisibility::exact();

// The reference's visible voxels at (p, yaw) in the grid evaluator's visibleVoxels order (by
// packed key).
std::vector<VoxelKey> referenceVoxels(const ReferenceViewGain& reference, const Vec3& p, double yaw,
                                      const ViewGainOptions& options = {}) {
  std::vector<VoxelKey> keys;
  reference.visibleVoxels(p, yaw, options, keys);
  std::sort(keys.begin(), keys.end(),
            [](const VoxelKey& x, const VoxelKey& y) { return x.packed() < y.packed(); });
  return keys;
}

class GridGainTest : public test::GainMapFixture {
 protected:
  // A wall at x = 2.2, a pillar at (-1.5, 1.5) and a slanted plate, scanned from two points so
  // the map has free, occupied and unknown space with shadows in several directions.
  void buildScene() {
    std::vector<Eigen::Vector3f> endpoints = test::wallAndPillar();
    for (int i = 0; i < 12; ++i)
      for (int j = 0; j < 12; ++j)
        endpoints.emplace_back(-2.0f + 0.1f * i, -2.5f + 0.05f * j, -0.5f + 0.1f * i);
    insert(Vec3(0.05, 0.02, 0.03), endpoints);
    insert(Vec3(-0.7, -0.9, 0.4), endpoints);
  }
};

const std::vector<Vec3>& positions() {
  static const std::vector<Vec3> p = {Vec3(0.13, 0.27, 0.31), Vec3(-0.5, -1.0, 0.0),
                                      Vec3(1.0, 1.0, -0.5), Vec3(-0.33, 0.61, -0.77)};
  return p;
}

TEST_F(GridGainTest, ExactModeSeesExactlyTheReferenceVoxelsThroughOcclusion) {
  buildScene();
  const Rig rig = rig4(0.0);  // cameras at the body centre: the one approximation vanishes
  const GridViewGain fast(map_, rig, bircher_, workspace(), 0.0, kExact);
  const ReferenceViewGain reference(map_, rig, bircher_, workspace());
  for (const Vec3& p : positions())
    for (double yaw : {0.0, 0.7, -2.4, 3.0}) {
      std::vector<VoxelKey> a;
      fast.visibleVoxels(p, yaw, {}, a);
      const std::vector<VoxelKey> b = referenceVoxels(reference, p, yaw);
      ASSERT_GT(b.size(), 300u);
      EXPECT_EQ(a, b) << "position " << p.transpose() << " yaw " << yaw;
    }
}

// Exact rays start with the free part of the line skipped (the key box between the origin and a
// voxel whose every lattice path is free) and walk the rest on local cells; scattered clutter,
// viewpoints on a voxel corner, a face and a centre (ties in the walk's axis choice) and lines
// along the grid axes must still give exactly the reference's voxels.
TEST_F(GridGainTest, ExactRaysThroughClutterSeeExactlyTheReferenceVoxels) {
  std::vector<Eigen::Vector3f> endpoints = test::wallAndPillar();
  for (int i = 0; i < 60; ++i)
    endpoints.emplace_back(-3.9f + 0.1f * float((i * 37) % 78), -3.9f + 0.1f * float((i * 53) % 78),
                           -1.5f + 0.1f * float((i * 17) % 30));
  insert(Vec3(0.05, 0.02, 0.03), endpoints);
  insert(Vec3(-1.1, 0.9, -0.2), endpoints);
  const Rig rig = rig4(0.0);
  const GridViewGain fast(map_, rig, bircher_, workspace(), 0.0, kExact);
  const ReferenceViewGain reference(map_, rig, bircher_, workspace());
  std::size_t rays = 0;
  for (const Vec3& p : {Vec3(0.0, 0.0, 0.0), Vec3(0.2, 0.2, 0.2), Vec3(0.4, -0.2, 0.0),
                        Vec3(-0.8, 0.4, 0.37), Vec3(0.61, -1.13, -0.29)})
    for (double yaw : {0.0, std::numbers::pi / 2, 0.7, -2.4, 3.0}) {
      std::vector<VoxelKey> a;
      fast.visibleVoxels(p, yaw, {}, a);
      rays += GridViewGain::lastStats().rays;
      const std::vector<VoxelKey> b = referenceVoxels(reference, p, yaw);
      EXPECT_EQ(a, b) << "position " << p.transpose() << " yaw " << yaw;
    }
  EXPECT_GT(rays, 1000u) << "the exact rays were hardly exercised";
}

// Columns behind a wall as tall as the workspace are hidden all through: the pass skips them
// without reading them (hidden_columns), and the voxels seen and the gains stay the reference's.
TEST_F(GridGainTest, ColumnsNoFreePathEntersAreSkippedWithTheReferenceVoxels) {
  std::vector<Eigen::Vector3f> endpoints;
  for (int iy = -60; iy <= 60; ++iy)
    for (int iz = -24; iz <= 24; ++iz) endpoints.emplace_back(2.2f, 0.1f * iy, 0.1f * iz);
  insert(Vec3(0.05, 0.02, 0.03), endpoints);
  insert(Vec3(-0.7, -0.9, 0.4), endpoints);
  const Rig rig = rig4(0.0);
  const GridViewGain fast(map_, rig, bircher_, workspace(), 0.0, kExact);
  const ReferenceViewGain reference(map_, rig, bircher_, workspace());
  const std::vector<double> yaws = yawSet(8);
  for (const Vec3& p : {Vec3(0.13, 0.27, 0.31), Vec3(0.9, -0.4, -0.2)}) {
    std::vector<VoxelKey> a;
    fast.visibleVoxels(p, 0.0, {}, a);
    EXPECT_GT(GridViewGain::lastStats().hidden_columns, 100u) << "position " << p.transpose();
    const std::vector<VoxelKey> b = referenceVoxels(reference, p, 0.0);
    ASSERT_GT(b.size(), 100u);
    EXPECT_EQ(a, b) << "position " << p.transpose();
    std::vector<double> g(yaws.size()), r(yaws.size());
    fast.evaluate(p, yaws, g, {});
    EXPECT_GT(GridViewGain::lastStats().hidden_columns, 100u) << "position " << p.transpose();
    reference.evaluate(p, yaws, r, {});
    EXPECT_EQ(g, r) << "position " << p.transpose();  // Bircher: integer sums
  }
}

// Level cameras leave azimuths no view reaches (front, left, right: the back and the gaps
// between them): the pass skips the columns there that no seen column's key box holds
// (unneeded_columns), and the voxels seen and the gains stay the reference's.
TEST_F(GridGainTest, ColumnsNoViewNeedsAreSkippedWithTheReferenceVoxels) {
  buildScene();
  const Rig rig = test::rig3(0.0, kRange);
  const GridViewGain fast(map_, rig, bircher_, workspace(), 0.0, kExact);
  const ReferenceViewGain reference(map_, rig, bircher_, workspace());
  std::size_t skipped = 0;
  for (const Vec3& p : positions())
    for (double yaw : {0.0, 0.7, -2.4, 3.0, std::numbers::pi / 4}) {
      std::vector<VoxelKey> a;
      fast.visibleVoxels(p, yaw, {}, a);
      skipped += GridViewGain::lastStats().unneeded_columns;
      const std::vector<VoxelKey> b = referenceVoxels(reference, p, yaw);
      ASSERT_GT(b.size(), 100u);
      EXPECT_EQ(a, b) << "position " << p.transpose() << " yaw " << yaw;
      const double yaws[1] = {yaw};
      double g = 0.0, r = 0.0;
      fast.evaluate(p, yaws, std::span<double>(&g, 1), {});
      reference.evaluate(p, yaws, std::span<double>(&r, 1), {});
      EXPECT_EQ(g, r) << "position " << p.transpose() << " yaw " << yaw;  // Bircher: integers
    }
  EXPECT_GT(skipped, 100u) << "the skip was hardly exercised";
}

// Under Bircher's gain known voxels are worth 0: once valued, a column holding only such voxels
// (or none in range) is not read unless it lies in the key box of a column that may hold a
// candidate. The gains stay the reference's. All 8 yaws are evaluated, so the azimuth gate skips
// nothing and every skipped column is this rule's.
TEST_F(GridGainTest, ColumnsWithNothingWorthCountingAreSkippedWithTheReferenceGains) {
  // Known space: the slab 0.3 < x < 5.8 (a wall at its end, past which lies only the workspace's
  // edge), scanned from a grid of origins; unknown space on the other side.
  std::vector<Eigen::Vector3f> far;
  for (int iy = -80; iy <= 80; ++iy)
    for (int iz = -24; iz <= 24; ++iz) far.emplace_back(5.8f, 0.1f * iy, 0.1f * iz);
  for (double z : {-1.6, -0.8, 0.0, 0.8, 1.6})
    for (double y : {-5.0, -3.0, -1.0, 1.0, 3.0, 5.0}) insert(Vec3(0.3, y, z), far);
  const Rig rig = test::rig3(0.0, kRange);
  const GridViewGain fast(map_, rig, bircher_, workspace(), 0.0, kExact);
  const ReferenceViewGain reference(map_, rig, bircher_, workspace());
  const std::vector<double> yaws = yawSet(8);
  std::size_t skipped = 0;
  for (const Vec3& p : {Vec3(2.53, 0.27, 0.31), Vec3(2.9, -1.0, 0.0), Vec3(3.3, 0.4, -0.5)}) {
    std::vector<double> g(yaws.size()), warm(yaws.size()), r(yaws.size());
    fast.evaluate(p, yaws, warm, {});  // values the voxels: the known ones become 0
    fast.evaluate(p, yaws, g, {});
    skipped += GridViewGain::lastStats().unneeded_columns;
    reference.evaluate(p, yaws, r, {});
    for (std::size_t i = 0; i < yaws.size(); ++i) {
      EXPECT_EQ(g[i], r[i]) << "position " << p.transpose() << " yaw " << yaws[i];
      EXPECT_EQ(warm[i], r[i]) << "position " << p.transpose() << " yaw " << yaws[i];
    }
  }
  EXPECT_GT(skipped, 50u) << "the skip was hardly exercised";
}

// The pass keeps a column's visibility as bits, 64 voxels to a word. A tall workspace and a long
// range make columns of more than 64 voxels, with plates above and below the viewpoints, so that
// the upward and downward passes carry across words; exact mode must still see exactly the
// reference's voxels.
TEST_F(GridGainTest, ColumnsLongerThanOneWordSeeExactlyTheReferenceVoxels) {
  std::vector<Eigen::Vector3f> endpoints;
  for (int i = 0; i < 14; ++i)
    for (int j = 0; j < 14; ++j) {
      if ((i * j) % 4)
        endpoints.emplace_back(-2.6f + 0.4f * float(i), -2.6f + 0.4f * float(j), 9.1f);
      if ((i + j) % 3)
        endpoints.emplace_back(-2.6f + 0.4f * float(i), -2.6f + 0.4f * float(j), -11.3f);
    }
  for (int k = 0; k < 40; ++k) endpoints.emplace_back(1.3f, -0.9f, -12.0f + 0.6f * float(k));
  insert(Vec3(0.05, 0.02, 0.03), endpoints);
  insert(Vec3(-0.3, 0.4, -7.9), endpoints);
  constexpr double kTallRange = 26.0;  // the whole workspace in reach from each viewpoint
  const CameraIntrinsics k = test::smallIntrinsics(kTallRange);
  Rig rig;
  rig.name = "custom";
  rig.cameras = {bodyCamera("front", k), bodyCamera("up", k, 0.5, Vec3::Zero(), -1.1),
                 bodyCamera("down", k, -0.4, Vec3::Zero(), 1.1)};
  const Bounds tall{Vec3(-3, -3, -14), Vec3(3, 3, 14)};
  const GridViewGain fast(map_, rig, bircher_, tall, 0.0, kExact);
  const ReferenceViewGain reference(map_, rig, bircher_, tall);
  int span = 0;  // of the visible voxels' heights, in voxels
  for (const Vec3& p :
       {Vec3(0.13, 0.27, 0.31), Vec3(-0.5, -1.0, -8.2), Vec3(0.7, 0.2, 6.5), Vec3(0.2, -0.3, 12.2)})
    for (double yaw : {0.0, 2.1, -2.4}) {
      std::vector<VoxelKey> a;
      fast.visibleVoxels(p, yaw, {}, a);
      const std::vector<VoxelKey> b = referenceVoxels(reference, p, yaw);
      ASSERT_GT(b.size(), 300u);
      const auto [lo, hi] = std::minmax_element(
          b.begin(), b.end(), [](const VoxelKey& x, const VoxelKey& y) { return x.k[2] < y.k[2]; });
      span = std::max(span, hi->k[2] - lo->k[2]);
      EXPECT_EQ(a, b) << "position " << p.transpose() << " yaw " << yaw;
    }
  EXPECT_GT(span, 64) << "the columns fit in one word: the test would be vacuous";
}

TEST_F(GridGainTest, ExactModeGainsEqualTheReference) {
  buildScene();
  const Rig rig = rig4(0.0);
  const std::vector<double> yaws = yawSet(8);
  for (const GainFunction* gain :
       {static_cast<const GainFunction*>(&bircher_), static_cast<const GainFunction*>(&entropy_)}) {
    const GridViewGain fast(map_, rig, *gain, workspace(), 0.0, kExact);
    const ReferenceViewGain reference(map_, rig, *gain, workspace());
    for (const Vec3& p : positions()) {
      std::vector<double> g_fast(yaws.size()), g_ref(yaws.size());
      fast.evaluate(p, yaws, g_fast, {});
      reference.evaluate(p, yaws, g_ref, {});
      for (std::size_t i = 0; i < yaws.size(); ++i)
        EXPECT_NEAR(g_fast[i], g_ref[i], 1e-3 * std::max(1.0, g_ref[i]))
            << "position " << p.transpose() << " yaw " << yaws[i];
    }
  }
}

// With nothing occupied every line is free, so the frustum tests alone decide. Level cameras take
// the closed-form column intervals, the pitched one the per-voxel test; both must give exactly the
// reference's voxels, also for centres that lie exactly on a side plane or an image-row bound (a
// viewpoint on a voxel centre or face with 0.15 m arms puts many centres on the planes
// u = 0 and u = width: slope cx / fx = 2 / 3 = 0.4 m / 0.6 m) and at the range cap.
TEST_F(GridGainTest, FrustumColumnIntervalsEqualTheReferenceExactly) {
  const Rig rig = rig4(0.15);
  const GridViewGain fast(map_, rig, bircher_, workspace(), 0.0, kExact);
  const ReferenceViewGain reference(map_, rig, bircher_, workspace());
  const std::vector<Vec3> points = {Vec3(0.2, 0.2, 0.2), Vec3(0.0, 0.4, 0.0),
                                    Vec3(0.13, 0.27, 0.31), Vec3(-1.4, 0.6, -0.2)};
  const std::vector<double> yaws = {
      0.0, 0.7, -2.4, 3.0, 0.5 * std::numbers::pi, -0.25 * std::numbers::pi, 1e-9};
  for (const double range : {0.0, 2.6}) {
    ViewGainOptions options;
    options.max_range = range;
    for (const Vec3& p : points) {
      for (double yaw : yaws) {
        std::vector<VoxelKey> a;
        fast.visibleVoxels(p, yaw, options, a);
        const std::vector<VoxelKey> b = referenceVoxels(reference, p, yaw, options);
        ASSERT_GT(b.size(), 100u);
        EXPECT_EQ(a, b) << "position " << p.transpose() << " yaw " << yaw << " range " << range;
      }
      std::vector<double> g_fast(yaws.size()), g_ref(yaws.size());
      fast.evaluate(p, yaws, g_fast, options);
      reference.evaluate(p, yaws, g_ref, options);
      EXPECT_EQ(g_fast, g_ref) << "position " << p.transpose();  // Bircher: integer sums
    }
  }
}

// The ray mode's thresholds (0.2 / 0.8) with the rig presets' camera offsets; the default (soft)
// mode is checked against the reference in SoftVisibilityCastsNoRaysAndStaysClose.
// Every gain of `fast` within `tolerance` of the reference's (relative) at the test positions over
// 8 yaws, and the median relative error within 3 %.
void expectClose(const ViewGain& fast, const ViewGain& reference, double tolerance) {
  const std::vector<double> yaws = yawSet(8);
  std::vector<double> errors;
  for (const Vec3& p : positions()) {
    std::vector<double> g_fast(yaws.size()), g_ref(yaws.size());
    fast.evaluate(p, yaws, g_fast, {});
    reference.evaluate(p, yaws, g_ref, {});
    for (std::size_t i = 0; i < yaws.size(); ++i) {
      ASSERT_GT(g_ref[i], 0.0);
      EXPECT_NEAR(g_fast[i] / g_ref[i], 1.0, tolerance) << "position " << p.transpose();
      errors.push_back(std::abs(g_fast[i] / g_ref[i] - 1.0));
    }
  }
  std::nth_element(errors.begin(), errors.begin() + errors.size() / 2, errors.end());
  EXPECT_LE(errors[errors.size() / 2], 0.03) << "median relative error";
}

TEST_F(GridGainTest, RayThresholdsAndCameraOffsetsStayClose) {
  buildScene();
  const Rig rig = rig4(0.15);  // the rig presets' arm length
  const GridViewGain fast(map_, rig, bircher_, workspace(), 0.0, GridVisibility::rays());
  expectClose(fast, ReferenceViewGain(map_, rig, bircher_, workspace()), 0.1);
}

// soft_from: voxels in between count with their share of free paths instead of a ray. From 0 m
// no exact ray is cast and the gains stay close to the reference's; from beyond the range it is
// the default evaluator, gain for gain.
TEST_F(GridGainTest, SoftVisibilityCastsNoRaysAndStaysClose) {
  buildScene();
  const Rig rig = rig4(0.15);
  const std::vector<double> yaws = yawSet(8);
  const GridVisibility soft;  // the default: soft from 0 m
  ASSERT_EQ(soft.soft_from, 0.0);
  GridVisibility with_rays = soft;
  with_rays.soft_from = -1.0;
  GridVisibility far = soft;
  far.soft_from = 100.0;
  const GridViewGain fast(map_, rig, bircher_, workspace(), 0.0, soft);
  const GridViewGain rays(map_, rig, bircher_, workspace(), 0.0, with_rays);
  const GridViewGain beyond(map_, rig, bircher_, workspace(), 0.0, far);
  std::size_t ray_count = 0, soft_rays = 0;
  for (const Vec3& p : positions()) {
    std::vector<double> g_soft(yaws.size()), g_rays(yaws.size()), g_beyond(yaws.size());
    fast.evaluate(p, yaws, g_soft, {});
    soft_rays += GridViewGain::lastStats().rays;
    rays.evaluate(p, yaws, g_rays, {});
    ray_count += GridViewGain::lastStats().rays;
    beyond.evaluate(p, yaws, g_beyond, {});
    EXPECT_EQ(g_beyond, g_rays) << "position " << p.transpose();
  }
  EXPECT_GT(ray_count, 0u) << "the scene has no voxels in between: the test would be vacuous";
  EXPECT_EQ(soft_rays, 0u);
  expectClose(fast, ReferenceViewGain(map_, rig, bircher_, workspace()), 0.15);
}

// A voxel in between adds its value times its share of free paths: with only such voxels' shares
// in play, a soft gain lies between the gain that drops them all and the one that counts them all.
TEST_F(GridGainTest, SoftVisibilityWeighsBetweenHiddenAndVisible) {
  buildScene();
  const Rig rig = rig4(0.0);
  const std::vector<double> yaws = yawSet(8);
  const GridVisibility soft{0.2f, 0.8f, 1, 0.0};
  const GridVisibility none{0.999f, 0.999f, 1, -1.0};  // in between counts as hidden
  const GridVisibility all{0.001f, 0.001f, 1, -1.0};   // in between counts as visible
  const GridViewGain g_soft(map_, rig, entropy_, workspace(), 0.0, soft);
  const GridViewGain g_none(map_, rig, entropy_, workspace(), 0.0, none);
  const GridViewGain g_all(map_, rig, entropy_, workspace(), 0.0, all);
  bool strictly = false;
  for (const Vec3& p : positions()) {
    std::vector<double> a(yaws.size()), lo(yaws.size()), hi(yaws.size());
    g_soft.evaluate(p, yaws, a, {});
    g_none.evaluate(p, yaws, lo, {});
    g_all.evaluate(p, yaws, hi, {});
    for (std::size_t i = 0; i < yaws.size(); ++i) {
      EXPECT_GE(a[i], lo[i] - 1e-6 * hi[i]) << "position " << p.transpose();
      EXPECT_LE(a[i], hi[i] + 1e-6 * hi[i]) << "position " << p.transpose();
      strictly = strictly || (a[i] > lo[i] + 1e-3 && a[i] < hi[i] - 1e-3);
    }
  }
  EXPECT_TRUE(strictly) << "no voxel was weighed by its share";
}

TEST_F(GridGainTest, CachedValuesFollowTheMapRevision) {
  const Rig rig = rig4(0.0);
  const GridViewGain fast(map_, rig, bircher_, workspace(), 0.0, kExact);
  const ReferenceViewGain reference(map_, rig, bircher_, workspace());
  const std::vector<double> yaws = yawSet(4);
  std::vector<double> before(4), after(4), ref(4);
  fast.evaluate(positions()[0], yaws, before, {});
  const std::uint64_t revision = map_.revision();
  buildScene();  // much of the view becomes known: Bircher's gain must drop
  ASSERT_NE(map_.revision(), revision);
  fast.evaluate(positions()[0], yaws, after, {});
  reference.evaluate(positions()[0], yaws, ref, {});
  for (std::size_t i = 0; i < 4; ++i) {
    EXPECT_LT(after[i], before[i]);
    EXPECT_NEAR(after[i], ref[i], 1e-6) << "stale cached occupancy or values";
  }
}

// Once valued, voxels worth 0 (every known voxel under Bircher's gain) leave the candidates: the
// second call at a pose looks at fewer voxels and gives bit-identical gains, equal to the
// reference's; under the entropy gain no voxel is worth 0, so nothing is dropped.
TEST_F(GridGainTest, VoxelsKnownToBeWorthNothingAreSkippedWithTheSameGains) {
  buildScene();
  const Rig rig = rig4(0.0);
  const std::vector<double> yaws = yawSet(8);
  const GridViewGain entropy(map_, rig, entropy_, workspace(), 0.0, kExact);
  const ReferenceViewGain reference(map_, rig, bircher_, workspace());
  std::vector<double> first(yaws.size()), second(yaws.size()), ref(yaws.size());
  for (const Vec3& p : positions()) {
    const GridViewGain fresh(map_, rig, bircher_, workspace(), 0.0, kExact);
    fresh.evaluate(p, yaws, first, {});
    const std::size_t looked_at_first = GridViewGain::lastStats().in_view;
    fresh.evaluate(p, yaws, second, {});
    const std::size_t looked_at_again = GridViewGain::lastStats().in_view;
    EXPECT_LT(looked_at_again, looked_at_first) << "position " << p.transpose();
    EXPECT_EQ(second, first) << "position " << p.transpose();
    reference.evaluate(p, yaws, ref, {});
    for (std::size_t i = 0; i < yaws.size(); ++i)
      EXPECT_EQ(second[i], ref[i]) << "position " << p.transpose();  // Bircher: integer sums

    entropy.evaluate(p, yaws, first, {});
    const std::size_t entropy_first = GridViewGain::lastStats().in_view;
    entropy.evaluate(p, yaws, second, {});
    EXPECT_EQ(GridViewGain::lastStats().in_view, entropy_first);
    EXPECT_EQ(second, first);
  }
}

// The cache keeps the bricks of blocks no scan changed since they were read: after a scan far
// away nothing is read again, after one in view only the changed blocks are; the gains are a
// fresh evaluator's either way.
TEST_F(GridGainTest, BricksOfUnchangedBlocksAreKeptAcrossRevisions) {
  buildScene();
  const Rig rig = rig4(0.0);
  const GridViewGain kept(map_, rig, bircher_, workspace(), 0.0, kExact);
  const std::vector<double> yaws = yawSet(4);
  const Vec3 at = positions()[0];
  // Another evaluator on another thread (the cache is per thread: one here would reset it).
  auto fresh = [&] {
    std::vector<double> g(4);
    std::thread([&] {
      const GridViewGain other(map_, rig, bircher_, workspace(), 0.0, kExact);
      other.evaluate(at, yaws, g, {});
    }).join();
    return g;
  };
  std::vector<double> g(4);
  kept.evaluate(at, yaws, g, {});
  const std::size_t first = GridViewGain::lastStats().bricks_filled;
  ASSERT_GT(first, 10u);

  // A scan 7 m away (the evaluator reads bricks within about 4.5 m): nothing to read again.
  std::vector<Eigen::Vector3f> far;
  for (int i = 0; i < 20; ++i) far.emplace_back(5.5f, 4.5f - 0.05f * i, 1.0f + 0.04f * i);
  const std::uint64_t revision = map_.revision();
  insert(Vec3(5.5, 5.5, 1.5), far);
  ASSERT_GT(map_.revision(), revision);
  kept.evaluate(at, yaws, g, {});
  EXPECT_EQ(GridViewGain::lastStats().bricks_filled, 0u);
  EXPECT_EQ(g, fresh());

  // A scan through the view: the blocks it changed are read again, the others kept.
  std::vector<Eigen::Vector3f> near;
  for (int i = 0; i < 30; ++i) near.emplace_back(-1.0f + 0.1f * i, 1.8f, 0.2f);
  insert(Vec3(0.2, 0.3, 0.3), near);
  kept.evaluate(at, yaws, g, {});
  const std::size_t again = GridViewGain::lastStats().bricks_filled;
  EXPECT_GT(again, 0u);
  EXPECT_LT(again, first);
  EXPECT_EQ(g, fresh());
}

TEST_F(GridGainTest, TwoEvaluatorsOnOneThreadDoNotShareCachedValues) {
  buildScene();
  const Rig rig = rig4(0.0);
  const GridViewGain counts(map_, rig, bircher_, workspace(), 0.0, kExact);
  const GridViewGain entropy(map_, rig, entropy_, workspace(), 0.0, kExact);
  const ReferenceViewGain reference(map_, rig, entropy_, workspace());
  const std::vector<double> yaws = yawSet(4);
  std::vector<double> a(4), b(4), ref(4);
  counts.evaluate(positions()[1], yaws, a, {});
  entropy.evaluate(positions()[1], yaws, b, {});
  reference.evaluate(positions()[1], yaws, ref, {});
  for (std::size_t i = 0; i < 4; ++i) EXPECT_NEAR(b[i], ref[i], 1e-3 * ref[i]);
}

TEST_F(GridGainTest, BatchSingleYawsAndCallOrderGiveIdenticalGains) {
  buildScene();
  const Rig rig = rig4(0.15);
  const std::vector<double> yaws = yawSet(6);
  std::vector<double> cold(yaws.size()), warm(yaws.size());
  {
    const GridViewGain fast(map_, rig, entropy_, workspace());
    fast.evaluate(positions()[2], yaws, cold, {});
  }
  const GridViewGain fast(map_, rig, entropy_, workspace());
  for (const Vec3& p : positions()) {  // fill the cache from elsewhere first
    std::vector<double> g(yaws.size());
    fast.evaluate(p, yaws, g, {});
  }
  fast.evaluate(positions()[2], yaws, warm, {});
  EXPECT_EQ(cold, warm);
  for (std::size_t i = 0; i < yaws.size(); ++i) {
    double g = 0.0;
    fast.evaluate(positions()[2], std::span<const double>(&yaws[i], 1), std::span<double>(&g, 1),
                  {});
    EXPECT_DOUBLE_EQ(g, warm[i]);
  }
}

TEST_F(GridGainTest, UnalignedYawsUseTheTableConservatively) {
  buildScene();
  const Rig rig = rig4(0.0);
  const GridViewGain fast(map_, rig, bircher_, workspace(), 0.0, kExact);
  const ReferenceViewGain reference(map_, rig, bircher_, workspace());
  const std::vector<double> yaws = {0.0123, -1.234567, 2.9999, 0.5 * std::numbers::pi + 1e-4};
  std::vector<double> a(yaws.size()), b(yaws.size());
  fast.evaluate(positions()[0], yaws, a, {});
  reference.evaluate(positions()[0], yaws, b, {});
  for (std::size_t i = 0; i < yaws.size(); ++i) EXPECT_DOUBLE_EQ(a[i], b[i]) << yaws[i];
}

// rrt_nbv on the grid evaluator: a seed fixes the tree, whether the evaluator's cache is cold
// (a new evaluator) or warm (filled by an earlier plan on the same map revision).
// The small map's planner: a tree of at least 20 nodes, 3 m gain range, 1 m edges.
rrt::Settings smallPlanner(rrt::Orientation orientation) {
  rrt::Settings settings;
  settings.initial_iterations = 20;
  settings.gain_range = 3.0;
  settings.extension_range = 1.0;
  settings.uav_radius = 0.3;
  settings.orientation = orientation;
  return settings;
}

// Every node of a tree (position, heading, gain, value) and the best node's index, as numbers.
std::vector<double> treeNumbers(const rrt::Tree& tree) {
  std::vector<double> out;
  for (std::size_t i = 1; i < tree.size(); ++i) {
    const rrt::Node& n = tree.node(int(i));
    out.insert(out.end(), {n.pose.position.x(), n.pose.position.y(), n.pose.position.z(),
                           n.pose.yaw, n.gain, n.value});
  }
  out.push_back(tree.best());
  return out;
}

TEST_F(GridGainTest, PlannerTreeIsFixedBySeedWithColdOrWarmCache) {
  buildScene();
  const Rig rig = rig4(0.15);
  const MapCollisionChecker collision(map_);
  const rrt::Settings settings = smallPlanner(rrt::Orientation::kGreedyQuantized);
  const auto plan = [&](const ViewGain& view, std::uint64_t seed) {
    Services services;
    services.collision = &collision;
    services.view_gain = &view;
    services.workspace = workspace();
    services.seed = seed;
    rrt::Explorer explorer(settings, services);
    PlanRequest request;
    request.current.position = Vec3(0.05, 0.02, 0.03);
    explorer.plan(request);
    return treeNumbers(explorer.tree());
  };
  const GridViewGain view(map_, rig, entropy_, workspace());
  const std::vector<double> cold = plan(view, 5);
  ASSERT_GE(cold.size(), 20u * 6u);
  EXPECT_EQ(plan(view, 5), cold);  // warm cache
  const GridViewGain fresh(map_, rig, entropy_, workspace());
  EXPECT_EQ(plan(fresh, 5), cold);
  EXPECT_NE(plan(view, 6), cold);
}

// The planner values its first initial_iterations nodes in one batch, which the grid spreads over
// TBB's threads: two plans in a row (the second re-inserts the remembered branch) give the same
// trees, values and paths as valuing every node one by one on the calling thread.
TEST_F(GridGainTest, PlannerTreeIsTheSameWithBatchedOrOneByOneGains) {
  buildScene();
  const Rig rig = rig4(0.15);
  const MapCollisionChecker collision(map_);
  struct OneByOne : ViewGain {  // hides the batch: the SDK's default, in order on this thread
    const ViewGain& inner;
    explicit OneByOne(const ViewGain& v) : inner(v) {}
    void evaluate(const Vec3& p, std::span<const double> yaws, std::span<double> gains,
                  const ViewGainOptions& o) const override {
      inner.evaluate(p, yaws, gains, o);
    }
  };
  struct Counted : OneByOne {  // passes batches on, counting their viewpoints
    mutable std::size_t batched = 0;
    using OneByOne::OneByOne;
    void evaluateBatch(std::span<const ViewQuery> q, const ViewGainOptions& o) const override {
      batched += q.size();
      inner.evaluateBatch(q, o);
    }
  };
  for (const rrt::Orientation orientation :
       {rrt::Orientation::kUniform, rrt::Orientation::kGreedyQuantized}) {
    const rrt::Settings settings = smallPlanner(orientation);
    const auto plans = [&](const ViewGain& view) {
      Services services;
      services.collision = &collision;
      services.view_gain = &view;
      services.workspace = workspace();
      services.seed = 9;
      rrt::Explorer explorer(settings, services);
      std::vector<double> out;
      PlanRequest request;
      request.current.position = Vec3(0.05, 0.02, 0.03);
      for (int step = 0; step < 2; ++step) {
        const PlanResult r = explorer.plan(request);
        EXPECT_EQ(r.status, PlanStatus::kOk);
        const std::vector<double> tree = treeNumbers(explorer.tree());
        out.insert(out.end(), tree.begin(), tree.end());
        if (!r.path.empty()) request.current = r.path.front();
      }
      return out;
    };
    const GridViewGain grid(map_, rig, entropy_, workspace());
    const Counted batched(grid);
    const std::vector<double> with_batches = plans(batched);
    EXPECT_GE(batched.batched, 2u * 20u);
    ASSERT_GE(with_batches.size(), 2u * 20u * 6u);
    const GridViewGain fresh(map_, rig, entropy_, workspace());
    const OneByOne one_by_one(fresh);
    EXPECT_EQ(plans(one_by_one), with_batches);
  }
}

// Every evaluator of the bench spreads a batch over TBB's threads: the gains are exactly those of
// evaluate() one viewpoint after the other.
TEST_F(GridGainTest, EveryEvaluatorsBatchGivesItsOneByOneGains) {
  buildScene();
  const Rig rig = rig4(0.15);
  const std::vector<double> yaws = yawSet(8);
  const GridViewGain grid(map_, rig, entropy_, workspace());
  const ReferenceViewGain reference(map_, rig, entropy_, workspace());
  const PanoramaViewGain panorama(map_, rig, entropy_, workspace());
  const MapViewGain pixel_rays(map_, rig, entropy_, workspace());
  std::vector<Vec3> points;
  for (int i = 0; i < 24; ++i)
    points.push_back(Vec3(-1.5 + 0.13 * i, 1.2 - 0.11 * i, -0.6 + 0.05 * i));
  for (const ViewGain* view :
       std::initializer_list<const ViewGain*>{&grid, &reference, &panorama, &pixel_rays}) {
    std::vector<double> batched(points.size() * yaws.size()), single(batched.size());
    std::vector<ViewQuery> queries;
    for (std::size_t i = 0; i < points.size(); ++i)
      queries.push_back(
          {points[i], yaws, std::span<double>(&batched[i * yaws.size()], yaws.size())});
    view->evaluateBatch(queries, {});
    for (std::size_t i = 0; i < points.size(); ++i)
      view->evaluate(points[i], yaws, std::span<double>(&single[i * yaws.size()], yaws.size()), {});
    EXPECT_EQ(batched, single);
    EXPECT_GT(*std::max_element(single.begin(), single.end()), 0.0);
  }
}

TEST_F(GridGainTest, BadSettingsAreRejected) {
  const Rig rig = rig4(0.0);
  EXPECT_THROW(GridViewGain(map_, rig, bircher_, workspace(), 0.0, GridVisibility{0.6f, 0.4f, 1}),
               std::invalid_argument);
  EXPECT_THROW(GridViewGain(map_, rig, bircher_, workspace(), 0.0, GridVisibility{0.2f, 0.8f, 0}),
               std::invalid_argument);
  const GridViewGain fast(map_, rig, bircher_, workspace());
  std::vector<double> yaws(3), gains(2);
  EXPECT_THROW(fast.evaluate(Vec3::Zero(), yaws, gains, {}), std::invalid_argument);
}

}  // namespace
}  // namespace nbv
