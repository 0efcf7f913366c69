// MapViewGain with Bircher's gain against an independent brute force: for every ray of the
// subsampled pixel grid, every voxel whose box the segment [0, range] passes through (slab test on
// each candidate voxel), ordered by entry distance and cut after the first occupied voxel.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <set>
#include <tuple>
#include <vector>

#include "map/semantic_map.h"
#include "map/view_gain.h"
#include "map_test_scenes.h"
#include "plugins/gains/bircher/bircher_gain.h"

namespace nbv {
namespace {

constexpr double kRes = 0.4;
constexpr int kStride = 4;
constexpr double kRange = 3.0;

Camera frontCamera() {
  CameraIntrinsics k;
  k.width = 64;
  k.height = 48;
  k.fx = k.fy = 40.0;
  // Off the pixel grid so no ray runs exactly along a voxel face.
  k.cx = 31.7;
  k.cy = 23.3;
  k.max_range = kRange;
  return test::bodyCamera("front", k, 0.0, Vec3(0.1, 0.0, 0.05));
}

Rig oneCameraRig() {
  Rig rig;
  rig.name = "custom";
  rig.cameras = {frontCamera()};
  return rig;
}

Bounds workspace() { return Bounds{Vec3(-5, -5, -0.5), Vec3(10, 10, 1.5)}; }

MapConfig config() {
  MapConfig c;
  c.resolution = kRes;
  return c;
}

using KeyTuple = std::tuple<int, int, int>;

KeyTuple tupleOf(const VoxelKey& k) { return {k.k[0], k.k[1], k.k[2]}; }

// The voxels the rig sees at (position, yaw), by brute force, as a set of keys.
std::set<KeyTuple> bruteForceVisible(const SemanticMap& map, const Vec3& position, double yaw) {
  const Camera camera = frontCamera();
  const CameraIntrinsics& k = camera.intrinsics;
  const Transform world_T_camera = Pose{position, yaw}.transform() * camera.body_T_camera;
  const Vec3 o = world_T_camera.translation();
  const KeyCoder& coder = map.coder();
  const Bounds ws = workspace();
  std::set<KeyTuple> seen;
  for (int py = kStride / 2; py < k.height; py += kStride) {
    for (int px = kStride / 2; px < k.width; px += kStride) {
      const Vec3 d =
          (world_T_camera.linear() * Vec3((px + 0.5 - k.cx) / k.fx, (py + 0.5 - k.cy) / k.fy, 1.0))
              .normalized();
      const Vec3 e = o + kRange * d;
      const VoxelKey lo = coder.key(o.cwiseMin(e)), hi = coder.key(o.cwiseMax(e));
      std::vector<std::pair<double, VoxelKey>> crossed;
      VoxelKey key;
      for (int x = lo.k[0]; x <= hi.k[0]; ++x)
        for (int y = lo.k[1]; y <= hi.k[1]; ++y)
          for (int z = lo.k[2]; z <= hi.k[2]; ++z) {
            key.k[0] = std::uint16_t(x);
            key.k[1] = std::uint16_t(y);
            key.k[2] = std::uint16_t(z);
            const Vec3 c = coder.centre(key);
            double t0 = 0.0, t1 = kRange;
            for (int i = 0; i < 3; ++i) {
              const double a = c[i] - 0.5 * kRes, b = c[i] + 0.5 * kRes;
              if (d[i] == 0.0) {
                if (o[i] < a || o[i] >= b) t1 = -1.0;
                continue;
              }
              const double ta = (a - o[i]) / d[i], tb = (b - o[i]) / d[i];
              t0 = std::max(t0, std::min(ta, tb));
              t1 = std::min(t1, std::max(ta, tb));
            }
            if (t1 - t0 > 1e-9) crossed.emplace_back(t0, key);
          }
      std::sort(crossed.begin(), crossed.end(),
                [](const auto& a, const auto& b) { return a.first < b.first; });
      for (const auto& [t, voxel] : crossed) {
        if (ws.contains(coder.centre(voxel))) seen.insert(tupleOf(voxel));
        if (map.state(voxel).occupancy == Occupancy::kOccupied) break;
      }
    }
  }
  return seen;
}

double unknownCount(const SemanticMap& map, const std::set<KeyTuple>& keys) {
  double n = 0;
  for (const auto& [x, y, z] : keys) {
    VoxelKey k;
    k.k[0] = std::uint16_t(x);
    k.k[1] = std::uint16_t(y);
    k.k[2] = std::uint16_t(z);
    if (!map.state(k).observed) n += 1.0;
  }
  return n;
}

std::set<KeyTuple> toSet(const std::vector<VoxelKey>& keys) {
  std::set<KeyTuple> s;
  for (const auto& k : keys) s.insert(tupleOf(k));
  return s;
}

class MapViewGainTest : public ::testing::Test {
 protected:
  MapViewGainTest() : map_(config()) { gain_.configure(Params("gain"), Services{}); }

  // A wall of occupied voxels filling the x column [1.6, 2.0), scanned from behind (x = 2.5) so
  // the space in front of it stays unknown.
  void buildWall() {
    std::vector<Eigen::Vector3f> endpoints;
    for (int iy = 0; iy <= 66; ++iy)
      for (int iz = 0; iz <= 66; ++iz)
        endpoints.emplace_back(1.8f, -3.0f + 0.1f * iy, -3.0f + 0.1f * iz);
    test::insertPoints(map_, Vec3(2.5, 0.27, 0.31), endpoints);
  }

  SemanticMap map_;
  BircherGain gain_;
  const Vec3 position_ = Vec3(0.13, 0.27, 0.31);
};

TEST_F(MapViewGainTest, RayCountIsTheSubsampledPixelGrid) {
  const MapViewGain view(map_, oneCameraRig(), gain_, workspace(), {kStride, 0.0});
  EXPECT_EQ(view.rayCount(), std::size_t(16 * 12));
}

TEST_F(MapViewGainTest, EmptyMapGainIsTheNumberOfDistinctVoxelsCrossed) {
  const MapViewGain view(map_, oneCameraRig(), gain_, workspace(), {kStride, 0.0});
  for (double yaw : {0.0, 0.3, -2.0}) {
    const std::set<KeyTuple> expected = bruteForceVisible(map_, position_, yaw);
    ASSERT_GT(expected.size(), 100u);
    std::vector<VoxelKey> keys;
    view.visibleVoxels(position_, yaw, {}, keys);
    EXPECT_EQ(keys.size(), toSet(keys).size()) << "visible voxels are deduplicated";
    EXPECT_EQ(toSet(keys), expected) << "yaw " << yaw;
    double g = 0.0;
    const double yaws[1] = {yaw};
    view.evaluate(position_, yaws, std::span<double>(&g, 1), {});
    EXPECT_EQ(g, double(expected.size())) << "yaw " << yaw;
  }
}

TEST_F(MapViewGainTest, WorkspaceLimitsTheCountedVoxels) {
  const MapViewGain view(map_, oneCameraRig(), gain_, workspace(), {kStride, 0.0});
  std::vector<VoxelKey> keys;
  view.visibleVoxels(position_, 0.3, {}, keys);
  for (const auto& k : keys) ASSERT_TRUE(workspace().contains(map_.coder().centre(k)));
  // The full view reaches above z = 1.5, so a larger workspace counts more.
  const Bounds big{Vec3(-10, -10, -10), Vec3(10, 10, 10)};
  const MapViewGain wide(map_, oneCameraRig(), gain_, big, {kStride, 0.0});
  std::vector<VoxelKey> more;
  wide.visibleVoxels(position_, 0.3, {}, more);
  EXPECT_GT(more.size(), keys.size());
}

TEST_F(MapViewGainTest, MultipleYawsEqualSingleCallsAndAreDeterministic) {
  const MapViewGain view(map_, oneCameraRig(), gain_, workspace(), {kStride, 0.0});
  const std::vector<double> yaws = {0.0, 1.0, 2.0, -1.5};
  std::vector<double> together(yaws.size()), again(yaws.size());
  view.evaluate(position_, yaws, together, {});
  view.evaluate(position_, yaws, again, {});
  EXPECT_EQ(together, again);
  for (std::size_t i = 0; i < yaws.size(); ++i) {
    double g = 0.0;
    view.evaluate(position_, std::span<const double>(&yaws[i], 1), std::span<double>(&g, 1), {});
    EXPECT_EQ(g, together[i]);
  }
  std::vector<double> wrong(2);
  EXPECT_THROW(view.evaluate(position_, yaws, wrong, {}), std::invalid_argument);
}

TEST_F(MapViewGainTest, ShorterRangeSeesFewerVoxels) {
  const MapViewGain view(map_, oneCameraRig(), gain_, workspace(), {kStride, 0.0});
  double full = 0, short_range = 0, capped = 0;
  const double yaw[1] = {0.0};
  view.evaluate(position_, yaw, std::span<double>(&full, 1), {});
  ViewGainOptions o;
  o.max_range = 1.5;
  view.evaluate(position_, yaw, std::span<double>(&short_range, 1), o);
  EXPECT_LT(short_range, full);
  const MapViewGain capped_view(map_, oneCameraRig(), gain_, workspace(), {kStride, 1.5});
  capped_view.evaluate(position_, yaw, std::span<double>(&capped, 1), {});
  EXPECT_EQ(capped, short_range);
}

TEST_F(MapViewGainTest, WallBlocksTheGainBehindIt) {
  double empty_gain = 0.0;
  const double yaw[1] = {0.0};
  {
    const MapViewGain view(map_, oneCameraRig(), gain_, workspace(), {kStride, 0.0});
    view.evaluate(position_, yaw, std::span<double>(&empty_gain, 1), {});
  }
  buildWall();
  ASSERT_EQ(map_.state(map_.coder().key(Vec3(1.8, 0.27, 0.31))).occupancy, Occupancy::kOccupied);
  const MapViewGain view(map_, oneCameraRig(), gain_, workspace(), {kStride, 0.0});
  const std::set<KeyTuple> expected = bruteForceVisible(map_, position_, 0.0);
  std::vector<VoxelKey> keys;
  view.visibleVoxels(position_, 0.0, {}, keys);
  EXPECT_EQ(toSet(keys), expected);

  bool sees_wall = false;
  for (const auto& k : keys) {
    const Vec3 c = map_.coder().centre(k);
    EXPECT_LT(c.x(), 2.0) << "a voxel behind the wall is visible";
    sees_wall |= map_.state(k).occupancy == Occupancy::kOccupied;
  }
  EXPECT_TRUE(sees_wall) << "the first occupied voxel of a ray is part of the view";

  double g = 0.0;
  view.evaluate(position_, yaw, std::span<double>(&g, 1), {});
  EXPECT_EQ(g, unknownCount(map_, expected));
  EXPECT_LT(g, 0.5 * empty_gain);
}

// A gain that reads the class distribution: the probability of class 0.
class FirstClassGain : public GainFunction {
 public:
  void configure(const Params&, const Services&) override {}
  bool needsClassProbabilities() const override { return true; }
  void evaluate(const VoxelBatch& v, std::span<float> gains) const override {
    for (std::size_t i = 0; i < v.size; ++i)
      gains[i] = v.class_probs ? v.class_probs[i * std::size_t(v.num_classes)] : -1000.0f;
  }
};

TEST_F(MapViewGainTest, ClassProbabilitiesReachGainsThatAskForThem) {
  MapConfig c = config();
  c.classes.names = {"Unknown", "Sky", "Floor", "Vessel"};
  const SemanticMap semantic(c);
  const FirstClassGain first;
  const MapViewGain view(semantic, oneCameraRig(), first, workspace(), {kStride, 0.0});
  const MapViewGain count(semantic, oneCameraRig(), gain_, workspace(), {kStride, 0.0});
  double g = 0.0, n = 0.0;
  const double yaw[1] = {0.3};
  view.evaluate(position_, yaw, std::span<double>(&g, 1), {});
  count.evaluate(position_, yaw, std::span<double>(&n, 1), {});
  ASSERT_GT(n, 0.0);
  // Never-observed voxels have the uniform distribution.
  EXPECT_NEAR(g, n / 4.0, 1e-3);
}

TEST_F(MapViewGainTest, BircherWeightsAndVolumeFactor) {
  BircherGain weighted;
  Params p("gain");
  p.set("unknown", "2");
  p.set("free", "0.25");
  p.set("occupied", "-1");
  p.set("volume_factor", "true");
  weighted.configure(p, Services{});
  EXPECT_FALSE(weighted.needsClassProbabilities());
  const float probs[4] = {0.5f, 0.4f, 0.7f, 0.69f};
  const std::uint8_t observed[4] = {0, 1, 1, 1};
  VoxelBatch batch;
  batch.size = 4;
  batch.p_occupied = probs;
  batch.observed = observed;
  batch.voxel_volume = 0.064;
  float out[4];
  weighted.evaluate(batch, out);
  EXPECT_FLOAT_EQ(out[0], 2.0f * 0.064f);
  EXPECT_FLOAT_EQ(out[1], 0.25f * 0.064f);
  EXPECT_FLOAT_EQ(out[2], -1.0f * 0.064f);  // P = P_occ counts occupied, as in the map
  EXPECT_FLOAT_EQ(out[3], 0.25f * 0.064f);

  float plain[4];
  gain_.evaluate(batch, plain);
  EXPECT_EQ(plain[0], 1.0f);
  EXPECT_EQ(plain[1], 0.0f);
  EXPECT_EQ(plain[2], 0.0f);

  Params bad("gain");
  bad.set("occupied_threshold", "1.5");
  EXPECT_THROW(weighted.configure(bad, Services{}), ParamError);
}

}  // namespace
}  // namespace nbv
