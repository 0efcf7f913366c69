// The RRT node value of eq. 11 and the tree that accumulates it (plugins/planners/rrt_nbv).
#include <gtest/gtest.h>

#include <cmath>

#include "plugins/planners/rrt_nbv/rrt_tree.h"

namespace nbv::rrt {
namespace {

Pose at(double x, double y, double z, double yaw = 0.0) { return Pose{Vec3(x, y, z), yaw}; }

TEST(RrtValue, NodeValueIsEquation11) {
  EXPECT_DOUBLE_EQ(nodeValue(0.0, 10.0, 0.5, 0.0), 10.0);
  EXPECT_DOUBLE_EQ(nodeValue(3.0, 10.0, 0.5, 2.0), 3.0 + 10.0 * std::exp(-1.0));
  EXPECT_DOUBLE_EQ(nodeValue(3.0, 0.0, 0.5, 2.0), 3.0);
  EXPECT_DOUBLE_EQ(nodeValue(1.0, 4.0, 0.0, 100.0), 5.0);  // lambda = 0: no discount
  EXPECT_DOUBLE_EQ(nodeValue(0.0, 8.0, std::log(2.0), 1.0), 4.0);
}

TEST(RrtValue, ChainAccumulatesDiscountedGainsByPathLength) {
  Tree tree;
  tree.reset(at(0, 0, 0));
  const double lambda = 0.5;
  const int a = tree.add(0, at(3, 4, 0), 10.0, lambda);  // 5 m from the root
  const int b = tree.add(a, at(3, 4, 2), 6.0, lambda);   // 2 m further
  EXPECT_DOUBLE_EQ(tree.node(a).path_length, 5.0);
  EXPECT_DOUBLE_EQ(tree.node(b).edge_length, 2.0);
  EXPECT_DOUBLE_EQ(tree.node(b).path_length, 7.0);
  const double va = 10.0 * std::exp(-0.5 * 5.0);
  EXPECT_DOUBLE_EQ(tree.node(a).value, va);
  EXPECT_DOUBLE_EQ(tree.node(b).value, va + 6.0 * std::exp(-0.5 * 7.0));
  EXPECT_EQ(tree.best(), b);
  EXPECT_EQ(tree.branch(b), (std::vector<int>{a, b}));
  EXPECT_TRUE(tree.branch(0).empty());
}

TEST(RrtValue, EdgeDiscountUsesTheEdgeAlone) {
  Tree tree;
  tree.reset(at(0, 0, 0), 1.0);
  const int a = tree.add(0, at(2, 0, 0), 4.0, 1.0, DiscountCost::kEdgeLength);
  const int b = tree.add(a, at(3, 0, 0), 4.0, 1.0, DiscountCost::kEdgeLength);
  EXPECT_DOUBLE_EQ(tree.node(a).value, 1.0 + 4.0 * std::exp(-2.0));
  EXPECT_DOUBLE_EQ(tree.node(b).value, tree.node(a).value + 4.0 * std::exp(-1.0));
}

TEST(RrtValue, BestIsTheHighestValueAndTheEarliestAmongEquals) {
  Tree tree;
  tree.reset(at(0, 0, 0));
  EXPECT_EQ(tree.best(), 0);
  const int a = tree.add(0, at(1, 0, 0), 2.0, 0.0);
  tree.add(0, at(-1, 0, 0), 2.0, 0.0);  // same value: a stays best
  EXPECT_EQ(tree.best(), a);
  const int c = tree.add(0, at(0, 1, 0), 3.0, 0.0);
  EXPECT_EQ(tree.best(), c);
  tree.add(0, at(0, -1, 0), -5.0, 0.0);  // a negative gain never becomes best
  EXPECT_EQ(tree.best(), c);
}

TEST(RrtValue, NearestIsEuclideanWithLowestIndexOnTies) {
  Tree tree;
  tree.reset(at(0, 0, 0));
  tree.add(0, at(2, 0, 0), 0.0, 0.0);
  tree.add(0, at(0, 2, 0), 0.0, 0.0);
  EXPECT_EQ(tree.nearest(Vec3(1.9, 0.1, 0)), 1);
  EXPECT_EQ(tree.nearest(Vec3(0.1, 1.9, 0)), 2);
  EXPECT_EQ(tree.nearest(Vec3(1.5, 1.5, 0)), 1);  // equidistant from 1 and 2
  EXPECT_EQ(tree.nearest(Vec3(-1, -1, 0)), 0);
}

TEST(RrtValue, SteerCapsTheStep) {
  EXPECT_TRUE(steer(Vec3(0, 0, 0), Vec3(3, 4, 0), 1.0).isApprox(Vec3(0.6, 0.8, 0)));
  EXPECT_EQ(steer(Vec3(0, 0, 0), Vec3(0.3, 0.4, 0), 1.0), Vec3(0.3, 0.4, 0));
}

TEST(RrtValue, ShrinkStaysInsideTheBox) {
  const Bounds b{Vec3(0, 0, 0), Vec3(10, 1, 4)};
  const Bounds s = shrink(b, 0.6);
  EXPECT_EQ(s.min, Vec3(0.6, 0.5, 0.6));
  EXPECT_EQ(s.max, Vec3(9.4, 0.5, 3.4));  // y is narrower than 1.2 m: its middle
  Rng rng(3);
  for (int i = 0; i < 1000; ++i) ASSERT_TRUE(s.contains(sampleUniform(rng, s)));
}

}  // namespace
}  // namespace nbv::rrt
