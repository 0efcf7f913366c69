// The parallel free-space pass of SemanticMap::insertScan (parallel_fusion = true) gives the
// identical map to the serial reference path on real rendered scans of the CI dock (rig M3),
// whatever the thread count, including rays cut at a max range shorter than the scene.
#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <vector>

#include "loop/world.h"
#include "map/log_odds.h"
#include "map/semantic_map.h"
#include "render/renderer.h"
#include "render/rig.h"

namespace nbv {
namespace {

struct Scan {
  Vec3 origin;
  std::vector<Eigen::Vector3f> points;
  std::vector<float> probs;
};

std::vector<Scan> renderScans() {
  World world(std::string(NBV_SOURCE_DIR) + "/scenes/ci_dock/scene.yaml", 0.4);
  const Rig rig = rigPreset("M3");
  std::vector<Scan> scans;
  std::vector<Frame> frames;
  Pose pose = world.scene().start;
  for (int step = 0; step < 3; ++step) {
    world.renderer().renderRig(rig, pose, frames);
    for (std::size_t c = 0; c < frames.size(); ++c) {
      const Frame& f = frames[c];
      Scan scan;
      scan.origin = f.world_T_camera.translation();
      for (int y = 0; y < f.height; ++y)
        for (int x = 0; x < f.width; ++x) {
          const float d = f.depth[std::size_t(y) * f.width + x];
          if (!(d > 0.0f)) continue;
          const Vec3 pc = pixelRay(rig.cameras[c].intrinsics, x, y) * double(d);
          scan.points.push_back((f.world_T_camera * pc).cast<float>());
          const int label = f.labels.empty() ? 0 : f.labels[std::size_t(y) * f.width + x] % 3;
          for (int k = 0; k < 3; ++k) scan.probs.push_back(k == label ? 0.8f : 0.1f);
        }
      scans.push_back(std::move(scan));
    }
    pose.position += Vec3(2.5, 0.5, 0.3);
    pose.yaw += 0.8;
  }
  return scans;
}

SemanticMap fuse(const std::vector<Scan>& scans, bool parallel, double max_range) {
  MapConfig config;
  config.parallel_fusion = parallel;
  config.classes.names = {"a", "b", "c"};
  SemanticMap map(config);
  InverseModel model;
  model.name = "hornung";
  for (const Scan& s : scans) {
    std::vector<float> hits(s.points.size(), float(logOdds(0.7)));
    ScanInput in;
    in.origin = s.origin;
    in.endpoints = s.points;
    in.hit_log_odds = hits;
    in.class_probs = s.probs;
    in.max_range = max_range;
    map.insertScan(in, model);
  }
  return map;
}

void expectIdentical(const SemanticMap& a, const SemanticMap& b) {
  ASSERT_EQ(a.observedCount(), b.observedCount());
  std::vector<float> pa(3), pb(3);
  std::size_t checked = 0;
  a.forEachObserved([&](const VoxelKey& key, const VoxelState& s) {
    const VoxelState t = b.state(key);
    ASSERT_TRUE(t.observed);
    EXPECT_EQ(a.occupancyLogOdds(key), b.occupancyLogOdds(key));
    EXPECT_EQ(s.occupancy, t.occupancy);
    EXPECT_EQ(s.label, t.label);
    a.classProbabilities(key, pa);
    b.classProbabilities(key, pb);
    EXPECT_EQ(pa, pb);
    ++checked;
  });
  EXPECT_EQ(checked, a.observedCount());
}

TEST(FastFusion, ParallelPathGivesTheIdenticalMapOnRenderedScans) {
  const std::vector<Scan> scans = renderScans();
  ASSERT_EQ(scans.size(), 9u);
  std::size_t points = 0;
  for (const Scan& s : scans) points += s.points.size();
  ASSERT_GT(points, 100000u);
  for (double max_range : {20.0, 6.0}) {
    const SemanticMap serial = fuse(scans, false, max_range);
    ASSERT_GT(serial.observedCount(), 1000u);
    const SemanticMap parallel = fuse(scans, true, max_range);
    expectIdentical(serial, parallel);
    tbb::global_control one(tbb::global_control::max_allowed_parallelism, 1);
    const SemanticMap single = fuse(scans, true, max_range);
    expectIdentical(serial, single);
  }
}

}  // namespace
}  // namespace nbv
