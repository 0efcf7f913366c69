// The semantic gain steers the view: with a vessel on one side and a harbor wall on the other,
// equally far and equally uncertain, `vessel_bias` values the view of the vessel more and
// `uniform` values both the same (through the fast evaluator, as the planner sees them).
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <vector>

#include "map/grid_view_gain.h"
#include "map/semantic_map.h"
#include "map_test_scenes.h"
#include "plugins/gains/semantic/semantic_gain.h"

namespace nbv {
namespace {

Rig frontRig() {
  Rig rig;
  rig.cameras = {test::bodyCamera("front", test::smallIntrinsics(4.0))};
  return rig;
}

class SemanticBiasTest : public ::testing::Test {
 protected:
  SemanticBiasTest() : map_(config()) {
    // Vessel plane at x = 1.0 and wall plane at x = -0.6: voxel centres 0.8 m either side of the
    // position's voxel centre (0.2, 0.2, 0.2). Each surface voxel: its class at 0.5, others 0.125.
    std::vector<Eigen::Vector3f> endpoints;
    std::vector<float> probs;
    const int vessel = classes_.find("Vessel"), wall = classes_.find("Harbor wall");
    for (int side = 0; side < 2; ++side)
      for (int iy = -20; iy <= 20; ++iy)
        for (int iz = -20; iz <= 20; ++iz) {
          endpoints.emplace_back(side == 0 ? 1.0f : -0.6f, 0.2f + 0.1f * iy, 0.2f + 0.1f * iz);
          for (int k = 0; k < classes_.size(); ++k)
            probs.push_back(k == (side == 0 ? vessel : wall) ? 0.5f : 0.125f);
        }
    test::insertPoints(map_, position_, endpoints, 2.0f, probs);
  }
  MapConfig config() const {
    MapConfig c;
    c.resolution = 0.4;
    c.classes = classes_;
    return c;
  }
  // Gains facing the vessel (yaw 0) and facing the wall (yaw pi).
  std::pair<double, double> gains(const std::string& preset) const {
    Params p("gain");
    p.set("preset", preset);
    Services s;
    s.classes = &classes_;
    SemanticGain gain;
    gain.configure(p, s);
    const Bounds ws{Vec3(-2, -2, -2), Vec3(2.4, 2.4, 2.4)};
    const GridViewGain view(map_, frontRig(), gain, ws);
    const std::vector<double> yaws = {0.0, std::numbers::pi};
    std::vector<double> g(2);
    view.evaluate(position_, yaws, g, {});
    return {g[0], g[1]};
  }

  ClassSet classes_ = paperClasses();
  Vec3 position_ = Vec3(0.2, 0.2, 0.2);
  SemanticMap map_;
};

TEST_F(SemanticBiasTest, SurfacesCarryTheirClass) {
  std::vector<float> probs(5);
  ASSERT_TRUE(map_.classProbabilities(map_.coder().key(Vec3(1.0, 0.2, 0.2)), probs));
  EXPECT_GT(probs[std::size_t(classes_.find("Vessel"))], 0.4f);
  ASSERT_TRUE(map_.classProbabilities(map_.coder().key(Vec3(-0.6, 0.2, 0.2)), probs));
  EXPECT_GT(probs[std::size_t(classes_.find("Harbor wall"))], 0.4f);
}

TEST_F(SemanticBiasTest, VesselBiasPrefersTheVessel) {
  const auto [vessel, wall] = gains("vessel_bias");
  ASSERT_GT(wall, 0.0);
  EXPECT_GT(vessel, 1.05 * wall);
}

TEST_F(SemanticBiasTest, UniformDoesNotPreferIt) {
  const auto [vessel, wall] = gains("uniform");
  ASSERT_GT(wall, 0.0);
  EXPECT_NEAR(vessel / wall, 1.0, 0.01);
}

}  // namespace
}  // namespace nbv
