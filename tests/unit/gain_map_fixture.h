// A 0.4 m map with the Bircher and entropy gains configured with defaults: the base of the view-gain
// evaluator tests, which fill the map with test::insertPoints scans.
#pragma once

#include <gtest/gtest.h>

#include <vector>

#include "map/semantic_map.h"
#include "map_test_scenes.h"
#include "plugins/gains/bircher/bircher_gain.h"
#include "plugins/gains/entropy/entropy_gain.h"

namespace nbv::test {

class GainMapFixture : public ::testing::Test {
 protected:
  GainMapFixture() : map_(config()) {
    bircher_.configure(Params("gain"), Services{});
    entropy_.configure(Params("gain"), Services{});
  }
  static MapConfig config() {
    MapConfig c;
    c.resolution = 0.4;
    return c;
  }
  void insert(const Vec3& origin, const std::vector<Eigen::Vector3f>& endpoints) {
    insertPoints(map_, origin, endpoints);
  }

  SemanticMap map_;
  BircherGain bircher_;
  EntropyGain entropy_;
};

}  // namespace nbv::test
