// The plugin-facing map view: queries, class distributions and ray traversal with the end voxel.
#include "map/map_view.h"

#include <gtest/gtest.h>

#include <vector>

#include "map/log_odds.h"

namespace nbv {
namespace {

struct Fixture {
  MapConfig config;
  std::unique_ptr<SemanticMap> map;
  Fixture() {
    config.classes.names = {"Unknown", "Sky", "Floor"};
    map = std::make_unique<SemanticMap>(config);
    std::vector<Eigen::Vector3f> pts{{2.2f, 0.2f, 0.2f}};
    std::vector<float> hits{float(logOdds(0.7))};
    std::vector<float> probs{0.2f, 0.2f, 0.6f};
    ScanInput s;
    s.origin = Vec3(0.2, 0.2, 0.2);
    s.endpoints = pts;
    s.hit_log_odds = hits;
    s.class_probs = probs;
    InverseModel m;
    m.miss_log_odds = float(logOdds(0.4));
    map->insertScan(s, m);
  }
};

TEST(MapView, ForwardsMapProperties) {
  Fixture f;
  const Bounds ws{Vec3(-1, -1, -1), Vec3(3, 3, 3)};
  SemanticMapView view(*f.map, ws);
  EXPECT_EQ(view.resolution(), 0.4);
  EXPECT_EQ(view.classes().size(), 3);
  EXPECT_EQ(view.workspace().max, ws.max);
  EXPECT_EQ(view.revision(), 1u);
}

TEST(MapView, QueryReturnsVoxelStates) {
  Fixture f;
  SemanticMapView view(*f.map, Bounds{});
  const std::vector<Vec3> points{{2.3, 0.3, 0.1}, {1.0, 0.2, 0.2}, {5.0, 5.0, 5.0}, {1e9, 0, 0}};
  std::vector<VoxelState> states(points.size());
  view.query(points, states);
  EXPECT_EQ(states[0].occupancy, Occupancy::kOccupied);
  EXPECT_EQ(states[0].label, 2);
  EXPECT_EQ(states[1].occupancy, Occupancy::kFree);
  EXPECT_FALSE(states[2].observed);
  EXPECT_FALSE(states[3].observed);  // outside the key range: unknown, not an error
  std::vector<VoxelState> short_out(1);
  EXPECT_THROW(view.query(points, short_out), std::invalid_argument);

  std::vector<float> probs(3);
  EXPECT_TRUE(view.classProbabilities(Vec3(2.3, 0.3, 0.1), probs));
  EXPECT_NEAR(probs[2], 0.6f, 1e-6f);
  EXPECT_FALSE(view.classProbabilities(Vec3(5, 5, 5), probs));
  EXPECT_FLOAT_EQ(probs[0], 1.0f / 3.0f);
}

TEST(MapView, TraverseVisitsOriginFirstAndEndLast) {
  Fixture f;
  SemanticMapView view(*f.map, Bounds{});
  std::vector<Vec3> centres;
  std::vector<Occupancy> states;
  const std::size_t n = view.traverse(Vec3(0.2, 0.2, 0.2), Vec3(2.2, 0.2, 0.2),
                                      [&](const Vec3& c, const VoxelState& s) {
                                        centres.push_back(c);
                                        states.push_back(s.occupancy);
                                        return true;
                                      });
  ASSERT_EQ(n, 6u);
  ASSERT_EQ(centres.size(), 6u);
  for (int i = 0; i < 6; ++i) EXPECT_NEAR(centres[i].x(), 0.2 + 0.4 * i, 1e-12);
  for (int i = 0; i < 5; ++i) EXPECT_EQ(states[i], Occupancy::kFree);
  EXPECT_EQ(states[5], Occupancy::kOccupied);

  // The visitor stops the walk at the first occupied voxel it wants to stop at.
  std::size_t seen = 0;
  const std::size_t stopped = view.traverse(Vec3(0.2, 0.2, 0.2), Vec3(4.2, 0.2, 0.2),
                                            [&](const Vec3&, const VoxelState& s) {
                                              ++seen;
                                              return s.occupancy != Occupancy::kOccupied;
                                            });
  EXPECT_EQ(stopped, 6u);
  EXPECT_EQ(seen, 6u);

  // Origin and end in one voxel: that voxel once.
  EXPECT_EQ(view.traverse(Vec3(0.1, 0.1, 0.1), Vec3(0.3, 0.3, 0.3),
                          [](const Vec3&, const VoxelState&) { return true; }),
            1u);
  // Outside the key range: nothing.
  EXPECT_EQ(view.traverse(Vec3(0, 0, 0), Vec3(1e9, 0, 0),
                          [](const Vec3&, const VoxelState&) { return true; }),
            0u);
}

}  // namespace
}  // namespace nbv
