// The bundle traversal (bundle_traversal.h) marks exactly the union of OctoMap's per-ray walks, and
// SemanticMap's fast path gives OctoMap's insertPointCloud map voxel for voxel: on camera-like fans
// of rays (where bundles form), on rays exactly along axes and exact diagonals (walk ties), through
// voxel corners, with end points on faces and beyond max range, from an origin on a voxel boundary
// and corner; and the marks do not depend on the thread count.
#include <gtest/gtest.h>
#include <octomap/OcTree.h>
#include <tbb/global_control.h>

#include <Eigen/Geometry>
#include <cmath>
#include <set>
#include <vector>

#include "map/bundle_traversal.h"
#include "map/projective_traversal.h"
#include "map/log_odds.h"
#include "map/ray_keys.h"
#include "map/semantic_map.h"

namespace nbv {
namespace {

constexpr double kRes = 0.4;

// A pinhole-like fan: w x h rays in image order from `origin`, yaw `yaw`, hitting the inside of
// the box [-6.1, 9.05] x [-5.13, 7.07] x [-2.06, 4.11] (walls off the voxel faces; so neighbouring
// rays have neighbouring directions and end points, like a rendered depth image), optionally
// perturbed per ray.
// `on_faces`: the walls lie on voxel faces instead (like a floor at z = 0), so most end points are
// within float rounding of a face.
std::vector<Eigen::Vector3f> fan(const Eigen::Vector3f& origin, double yaw, int w, int h,
                                 Rng* jitter = nullptr, bool on_faces = false) {
  const Eigen::Vector3d lo = on_faces ? Eigen::Vector3d(-6.0, -5.2, -2.0)
                                      : Eigen::Vector3d(-6.1, -5.13, -2.06);
  const Eigen::Vector3d hi = on_faces ? Eigen::Vector3d(8.8, 7.2, 4.0)
                                      : Eigen::Vector3d(9.05, 7.07, 4.11);
  std::vector<Eigen::Vector3f> points;
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const double u = (x + 0.5) / w - 0.5, v = (y + 0.5) / h - 0.5;
      Eigen::Vector3d d(1.0, 1.4 * u, -0.9 * v);
      d = Eigen::Vector3d(std::cos(yaw) * d[0] - std::sin(yaw) * d[1],
                          std::sin(yaw) * d[0] + std::cos(yaw) * d[1], d[2])
              .normalized();
      double t = 1e30;
      for (int a = 0; a < 3; ++a) {
        if (d[a] > 0) t = std::min(t, (hi[a] - origin[a]) / d[a]);
        if (d[a] < 0) t = std::min(t, (lo[a] - origin[a]) / d[a]);
      }
      if (jitter) t *= jitter->uniform(0.6, 1.0);
      points.push_back((origin.cast<double>() + t * d).cast<float>());
    }
  return points;
}

// Rays built to hit the walk's special cases: along axes, exact diagonals (equal plane times on two
// or three axes), end points on faces, edges and corners, end in the origin's voxel, far beyond
// the max range, and outside the key space.
std::vector<Eigen::Vector3f> adversarial(const Eigen::Vector3f& o, Rng& rng) {
  std::vector<Eigen::Vector3f> p;
  for (int a = 0; a < 3; ++a)
    for (float s : {-1.0f, 1.0f}) {
      Eigen::Vector3f e = o;
      e[a] += s * 3.3f;
      p.push_back(e);
      e[a] = o[a] + s * 2.0f;  // a multiple of the resolution away: on a face if o is
      p.push_back(e);
    }
  for (int i = 0; i < 400; ++i) {
    const float s = float(0.3 + 0.05 * i), w = float(rng.uniform(-4.0, 4.0));
    p.emplace_back(o[0] + s, o[1] + s, o[2] + w);     // ties between x and y
    p.emplace_back(o[0] - s, o[1] + w, o[2] - s);     // ties between x and z
    p.emplace_back(o[0] + s, o[1] + s, o[2] + s);     // triple ties
    p.emplace_back(o[0] + w, o[1] + 0.0f, o[2] - s);  // zero y component
    p.emplace_back(float(0.4 * std::round((o[0] + w) / 0.4)), o[1] + s,
                   float(0.4 * std::round((o[2] + s) / 0.4)));  // end on an edge
  }
  p.emplace_back(o[0] + 0.01f, o[1], o[2]);                // ends in the origin's voxel
  p.emplace_back(o[0] + 40.0f, o[1] + 3.0f, o[2] - 1.0f);  // far beyond max range
  p.emplace_back(o[0] + 30000.0f, o[1], o[2]);             // outside the key space
  return p;
}

std::set<std::uint64_t> referenceUnion(const KeyCoder& coder, const Eigen::Vector3f& origin,
                                       const std::vector<Eigen::Vector3f>& ends) {
  std::set<std::uint64_t> keys;
  for (const auto& e : ends)
    forEachRayKey(coder, origin, e, [&](const VoxelKey& k) {
      keys.insert(k.packed());
      return true;
    });
  return keys;
}

std::set<std::uint64_t> marked(const MarkGrid& grid) {
  std::set<std::uint64_t> keys;
  const std::size_t blocks = grid.words.size() / MarkGrid::kWordsPerBlock;
  for (std::size_t b = 0; b < blocks; ++b) {
    const VoxelKey base = grid.blockOrigin(b);
    for (int z = 0; z < MarkGrid::kWordsPerBlock; ++z)
      for (std::uint64_t m = grid.words[b * MarkGrid::kWordsPerBlock + z]; m; m &= m - 1) {
        const int bit = std::countr_zero(m);
        VoxelKey k;
        k.k[0] = std::uint16_t(base.k[0] + (bit & 7));
        k.k[1] = std::uint16_t(base.k[1] + (bit >> 3));
        k.k[2] = std::uint16_t(base.k[2] + z);
        keys.insert(k.packed());
      }
  }
  return keys;
}

// Cuts rays at `reach` like insertScan does, so every end lies inside the mark grid.
std::vector<Eigen::Vector3f> cut(const Eigen::Vector3f& o, std::vector<Eigen::Vector3f> ends,
                                 float reach) {
  for (auto& e : ends) {
    const Eigen::Vector3f d = e - o;
    if (d.norm() > reach && d.norm() < 1000.0f) e = o + d.normalized() * reach;
  }
  return ends;
}

TEST(FusionParity, BundlesMarkTheUnionOfOctomapWalksOnFans) {
  const KeyCoder coder(kRes);
  Rng rng(5);
  const std::vector<Eigen::Vector3f> origins{
      {0.13f, 0.37f, 1.05f}, {0.4f, 0.8f, 1.2f}, {0.0f, 0.0f, 0.0f}, {2.61f, -1.9f, 0.77f}};
  std::size_t bundles = 0;
  for (std::size_t i = 0; i < origins.size(); ++i) {
    const Eigen::Vector3f& o = origins[i];
    for (bool jittered : {false, true}) {
      const auto ends = cut(o, fan(o, 0.9 * double(i), 160, 90, jittered ? &rng : nullptr), 9.0f);
      MarkGrid grid;
      BundleScratch scratch;
      ASSERT_TRUE(markRayBundles(coder, o, ends, 9.0, grid, scratch));
      const auto reference = referenceUnion(coder, o, ends);
      ASSERT_GT(reference.size(), 500u);
      EXPECT_EQ(marked(grid), reference) << "origin " << i << (jittered ? " jittered" : "");
      bundles += scratch.stats.bundles;
      EXPECT_LT(scratch.stats.fragile, ends.size() / 10);
    }
  }
  EXPECT_GT(bundles, 100u);
}

TEST(FusionParity, BundlesMatchOnTiesAxesFacesAndCorners) {
  const KeyCoder coder(kRes);
  Rng rng(9);
  std::size_t exact = 0;
  // Generic, on a voxel face in z, on a voxel corner, and at a voxel centre.
  const std::vector<Eigen::Vector3f> origins{
      {0.13f, 0.37f, 1.05f}, {0.13f, 0.37f, 1.2f}, {0.4f, 0.8f, 1.2f}, {0.2f, 0.2f, 0.2f}};
  for (const Eigen::Vector3f& o : origins) {
    const auto ends = cut(o, adversarial(o, rng), 12.0f);
    MarkGrid grid;
    BundleScratch scratch;
    ASSERT_TRUE(markRayBundles(coder, o, ends, 12.0, grid, scratch));
    EXPECT_EQ(marked(grid), referenceUnion(coder, o, ends)) << o.transpose();
    exact += scratch.stats.exact;
  }
  // The diagonals tie exactly: some decisions needed the walk's own sums.
  EXPECT_GT(exact, 0u);
}

TEST(FusionParity, MarksDoNotDependOnTheThreadCount) {
  const KeyCoder coder(kRes);
  Rng rng(13);
  const Eigen::Vector3f o(0.13f, 0.37f, 1.05f);
  auto ends = cut(o, fan(o, 0.3, 200, 120, &rng), 9.0f);
  const auto extra = cut(o, adversarial(o, rng), 9.0f);
  ends.insert(ends.end(), extra.begin(), extra.end());
  MarkGrid two, one;
  BundleScratch s2, s1;
  ASSERT_TRUE(markRayBundles(coder, o, ends, 9.0, two, s2));
  {
    tbb::global_control single(tbb::global_control::max_allowed_parallelism, 1);
    ASSERT_TRUE(markRayBundles(coder, o, ends, 9.0, one, s1));
  }
  EXPECT_EQ(two.words, one.words);
  EXPECT_EQ(two.lo[0], one.lo[0]);
}

// The image fan() draws its rays from: one ray per pixel.
ScanProjection fanCamera(double yaw, int w, int h) {
  ScanProjection p;
  const Eigen::Vector3d forward(std::cos(yaw), std::sin(yaw), 0.0);
  const Eigen::Vector3d right(-std::sin(yaw), std::cos(yaw), 0.0);
  p.camera_R_world.row(0) = right;
  p.camera_R_world.row(1) = -Eigen::Vector3d::UnitZ();
  p.camera_R_world.row(2) = forward;
  p.fx = w / 1.4, p.fy = h / 0.9, p.cx = 0.5 * w, p.cy = 0.5 * h;
  p.width = w, p.height = h;
  return p;
}

TEST(FusionParity, ProjectiveMarksTheUnionOfOctomapWalksOnFans) {
  const KeyCoder coder(kRes);
  Rng rng(5);
  const std::vector<Eigen::Vector3f> origins{
      {0.13f, 0.37f, 1.05f}, {0.5f, 0.9f, 1.3f}, {2.61f, -1.9f, 0.77f}};
  std::size_t boxes = 0, voxel_tests = 0;
  for (std::size_t i = 0; i < origins.size(); ++i) {
    const Eigen::Vector3f& o = origins[i];
    const double yaw = 0.9 * double(i);
    for (bool jittered : {false, true}) {
      const auto ends = cut(o, fan(o, yaw, 160, 90, jittered ? &rng : nullptr), 9.0f);
      const auto reference = referenceUnion(coder, o, ends);
      ASSERT_GT(reference.size(), 500u);
      // The fan's own image, none (a view along the mean direction), and a coarse, rolled one
      // that is not aligned with the rays: the projection only changes the speed.
      const ScanProjection own = fanCamera(yaw, 160, 90);
      ScanProjection rolled = fanCamera(yaw + 0.2, 37, 29);
      rolled.camera_R_world =
          Eigen::AngleAxisd(0.7, rolled.camera_R_world.row(2).transpose()).toRotationMatrix() *
          rolled.camera_R_world;
      rolled.fx = rolled.fy = 20.0;
      for (const ScanProjection* projection : {&own, static_cast<const ScanProjection*>(nullptr),
                                               static_cast<const ScanProjection*>(&rolled)}) {
        MarkGrid grid;
        ProjectiveScratch scratch;
        ASSERT_TRUE(markRaysProjective(coder, o, ends, {}, projection, 9.0, grid, scratch));
        EXPECT_EQ(marked(grid), reference)
            << "origin " << i << (jittered ? " jittered" : "")
            << (projection == &own ? " own" : projection ? " rolled" : " virtual");
        boxes += scratch.stats.boxes;
        voxel_tests += scratch.stats.voxel_tests;
      }
    }
  }
  // The pyramid settled most of the space by the box.
  EXPECT_GT(boxes, 0u);
  EXPECT_LT(voxel_tests, boxes);
}

// With hit_keys, the listed voxels may stay unmarked (the map gives them the occupied update);
// every other voxel of the union is marked, and nothing outside it. The list holds the end voxels
// of the rays in range and of rays that carve no free space (not in `ends`), as the map's
// free_stride mode gives it.
TEST(FusionParity, ProjectiveSkipsOnlyHitVoxels) {
  const KeyCoder coder(kRes);
  Rng rng(17);
  const Eigen::Vector3f o(0.13f, 0.37f, 1.05f);
  const auto full = fan(o, 0.5, 160, 90, &rng);
  const auto ends = cut(o, full, 6.0f);
  std::vector<VoxelKey> hit;
  std::set<std::uint64_t> hit_keys;
  for (std::size_t i = 0; i < ends.size(); ++i)
    if ((full[i] - o).norm() <= 6.0f) hit.push_back(coder.key(ends[i].cast<double>()));
  // Returns that carve no free space: a second, denser fan ending in range.
  for (const Eigen::Vector3f& p : cut(o, fan(o, 0.45, 200, 110, &rng), 5.5f))
    hit.push_back(coder.key(p.cast<double>()));
  for (const VoxelKey& k : hit) hit_keys.insert(k.packed());
  ASSERT_GT(hit_keys.size(), 100u);
  MarkGrid grid;
  ProjectiveScratch scratch;
  const ScanProjection camera = fanCamera(0.5, 160, 90);
  ASSERT_TRUE(markRaysProjective(coder, o, ends, hit, &camera, 6.0, grid, scratch));
  const auto reference = referenceUnion(coder, o, ends);
  const auto got = marked(grid);
  std::size_t skipped = 0;
  for (std::uint64_t k : reference)
    if (!got.count(k)) {
      EXPECT_TRUE(hit_keys.count(k)) << "a voxel that is not an end voxel was left unmarked";
      ++skipped;
    }
  for (std::uint64_t k : got) EXPECT_TRUE(reference.count(k));
  EXPECT_GT(skipped, 0u);
}

// Walls on voxel faces: the end points are "near face" rays, decided by the cells up to two voxel
// diagonals before their end and walked from there.
TEST(FusionParity, ProjectiveMatchesWithEndsOnVoxelFaces) {
  const KeyCoder coder(kRes);
  for (const Eigen::Vector3f& o : {Eigen::Vector3f(0.13f, 0.37f, 1.05f),
                                   Eigen::Vector3f(2.61f, -1.9f, 0.77f)}) {
    const auto ends = cut(o, fan(o, 0.7, 160, 90, nullptr, true), 12.0f);
    MarkGrid grid;
    ProjectiveScratch scratch;
    ASSERT_TRUE(markRaysProjective(coder, o, ends, {}, nullptr, 12.0, grid, scratch));
    EXPECT_EQ(marked(grid), referenceUnion(coder, o, ends)) << o.transpose();
    EXPECT_GT(scratch.tails.size(), ends.size() / 4);  // most ends lie on a face
  }
}

TEST(FusionParity, ProjectiveMatchesOnTiesAxesAndFaces) {
  const KeyCoder coder(kRes);
  Rng rng(9);
  const Eigen::Vector3f o(0.13f, 0.37f, 1.05f);
  const auto ends = cut(o, adversarial(o, rng), 12.0f);
  MarkGrid grid;
  ProjectiveScratch scratch;
  ASSERT_TRUE(markRaysProjective(coder, o, ends, {}, nullptr, 12.0, grid, scratch));
  EXPECT_EQ(marked(grid), referenceUnion(coder, o, ends));
  EXPECT_GT(scratch.stats.fragile, 0u);
  // An origin on one voxel face is fine; on an edge or corner it is declined (the caller takes
  // the bundle path).
  const Eigen::Vector3f face(0.13f, 0.37f, 1.2f);
  const auto face_ends = cut(face, adversarial(face, rng), 12.0f);
  ASSERT_TRUE(markRaysProjective(coder, face, face_ends, {}, nullptr, 12.0, grid, scratch));
  EXPECT_EQ(marked(grid), referenceUnion(coder, face, face_ends));
  const auto fan_ends = cut(face, fan(face, 0.4, 90, 60), 9.0f);
  ASSERT_TRUE(markRaysProjective(coder, face, fan_ends, {}, nullptr, 9.0, grid, scratch));
  EXPECT_EQ(marked(grid), referenceUnion(coder, face, fan_ends));
  for (const Eigen::Vector3f& edge : {Eigen::Vector3f(0.13f, 0.4f, 1.2f),
                                      Eigen::Vector3f(0.4f, 0.8f, 1.2f)})
    EXPECT_FALSE(markRaysProjective(coder, edge, cut(edge, adversarial(edge, rng), 12.0f), {},
                                    nullptr, 12.0, grid, scratch));
}

TEST(FusionParity, ProjectiveMarksDoNotDependOnTheThreadCount) {
  const KeyCoder coder(kRes);
  Rng rng(13);
  const Eigen::Vector3f o(0.13f, 0.37f, 1.05f);
  auto ends = cut(o, fan(o, 0.3, 200, 120, &rng), 9.0f);
  const auto extra = cut(o, adversarial(o, rng), 9.0f);
  ends.insert(ends.end(), extra.begin(), extra.end());
  const ScanProjection camera = fanCamera(0.3, 200, 120);
  MarkGrid two, one;
  ProjectiveScratch s2, s1;
  ASSERT_TRUE(markRaysProjective(coder, o, ends, {}, &camera, 9.0, two, s2));
  {
    tbb::global_control single(tbb::global_control::max_allowed_parallelism, 1);
    ASSERT_TRUE(markRaysProjective(coder, o, ends, {}, &camera, 9.0, one, s1));
  }
  EXPECT_EQ(two.words, one.words);
  EXPECT_EQ(marked(two), referenceUnion(coder, o, ends));
}

// OctoMap's map and ours on the same scans, every path: the same log-odds for every voxel either
// knows (OctoMap leaves expanded), and the same number of voxels.
void expectSameAsOctomap(const std::vector<Eigen::Vector3f>& origins,
                         const std::vector<std::vector<Eigen::Vector3f>>& scans, double max_range) {
  octomap::OcTree tree(kRes);
  InverseModel model;
  model.name = "hornung";
  model.miss_log_odds = tree.getProbMissLog();
  model.clamp_min_log_odds = tree.getClampingThresMinLog();
  model.clamp_max_log_odds = tree.getClampingThresMaxLog();
  for (std::size_t i = 0; i < scans.size(); ++i) {
    octomap::Pointcloud cloud;
    for (const auto& p : scans[i]) cloud.push_back(p[0], p[1], p[2]);
    const Eigen::Vector3f& o = origins[i];
    tree.insertPointCloud(cloud, octomap::point3d(o[0], o[1], o[2]), max_range, false, false);
  }
  using Traversal = MapConfig::Traversal;
  for (int path = 0; path < 4; ++path) {
    MapConfig config;
    config.parallel_fusion = path > 0;
    config.traversal = path == 1 ? Traversal::kRays
                       : path == 2 ? Traversal::kBundles
                                   : Traversal::kProjective;
    SemanticMap map(config);
    for (std::size_t i = 0; i < scans.size(); ++i) {
      std::vector<float> hits(scans[i].size(), tree.getProbHitLog());
      ScanInput scan;
      scan.origin = origins[i].cast<double>();
      scan.endpoints = scans[i];
      scan.hit_log_odds = hits;
      scan.max_range = max_range;
      map.insertScan(scan, model);
    }
    std::size_t voxels = 0;
    for (auto it = tree.begin_leafs(); it != tree.end_leafs(); ++it) {
      const unsigned size = 1u << (16 - it.getDepth());
      const octomap::OcTreeKey base = it.getIndexKey();
      for (unsigned x = 0; x < size; ++x)
        for (unsigned y = 0; y < size; ++y)
          for (unsigned z = 0; z < size; ++z) {
            VoxelKey k;
            k.k[0] = std::uint16_t(base[0] + x);
            k.k[1] = std::uint16_t(base[1] + y);
            k.k[2] = std::uint16_t(base[2] + z);
            ASSERT_TRUE(map.state(k).observed) << "path " << path;
            ASSERT_EQ(map.occupancyLogOdds(k), it->getLogOdds()) << "path " << path;
            ++voxels;
          }
    }
    EXPECT_EQ(voxels, map.observedCount()) << "path " << path;
    EXPECT_GT(voxels, 1000u);
  }
}

TEST(FusionParity, FastPathEqualsInsertPointCloudOnFans) {
  Rng rng(21);
  std::vector<Eigen::Vector3f> origins{
      {0.13f, 0.37f, 1.05f}, {0.4f, 0.8f, 1.2f}, {2.61f, -1.9f, 0.77f}, {0.13f, 0.37f, 1.05f}};
  std::vector<std::vector<Eigen::Vector3f>> scans;
  for (std::size_t i = 0; i < origins.size(); ++i)
    scans.push_back(fan(origins[i], 1.1 * double(i), 120, 70, i % 2 ? &rng : nullptr));
  // Max range 7: the far walls (up to ~13 m) are cut.
  expectSameAsOctomap(origins, scans, 7.0);
}

TEST(FusionParity, FastPathEqualsInsertPointCloudOnAdversarialRays) {
  Rng rng(23);
  const std::vector<Eigen::Vector3f> origins{
      {0.4f, 0.8f, 1.2f}, {0.2f, 0.2f, 0.2f}, {0.13f, 0.37f, 1.2f}};
  std::vector<std::vector<Eigen::Vector3f>> scans;
  for (const auto& o : origins) scans.push_back(adversarial(o, rng));
  expectSameAsOctomap(origins, scans, 10.0);
}

}  // namespace
}  // namespace nbv
