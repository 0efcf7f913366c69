// Parity with OctoMap 1.9: the same scans inserted into our map (Hornung model) and into
// octomap::OcTree::insertPointCloud (non-discretized, same max range) give the same log-odds, hence
// the same free / occupied / unknown state, for every key either knows; and our computeRayKeys
// gives OctoMap's keys on random rays, including rays starting and ending on voxel borders.
#include <gtest/gtest.h>
#include <octomap/OcTree.h>

#include <cmath>
#include <string>
#include <vector>

#include "map/log_odds.h"
#include "map/semantic_map.h"

namespace nbv {
namespace {

VoxelKey fromOctomap(const octomap::OcTreeKey& k) {
  VoxelKey v;
  v.k[0] = k[0], v.k[1] = k[1], v.k[2] = k[2];
  return v;
}

// Endpoints on the inside of the box [-4, 6] x [-3, 5] x [-1, 3] seen from `origin`, in
// directions drawn uniformly on the sphere.
std::vector<Eigen::Vector3f> boxScan(const Eigen::Vector3f& origin, int n, Rng& rng) {
  const Eigen::Vector3f lo(-4.0f, -3.0f, -1.0f), hi(6.0f, 5.0f, 3.0f);
  std::vector<Eigen::Vector3f> points;
  for (int i = 0; i < n; ++i) {
    const double z = rng.uniform(-1.0, 1.0), phi = rng.uniform(0.0, 6.283185307179586);
    const double r = std::sqrt(1.0 - z * z);
    const Eigen::Vector3d d(r * std::cos(phi), r * std::sin(phi), z);
    double t = 1e30;
    for (int a = 0; a < 3; ++a) {
      if (d[a] > 0) t = std::min(t, (hi[a] - origin[a]) / d[a]);
      if (d[a] < 0) t = std::min(t, (lo[a] - origin[a]) / d[a]);
    }
    points.push_back((origin.cast<double>() + t * d).cast<float>());
  }
  return points;
}

struct Pair {
  octomap::OcTree tree{0.4};
  SemanticMap map;
  InverseModel model;
  explicit Pair(const MapConfig& config) : map(config) {
    model.name = "hornung";
    model.miss_log_odds = tree.getProbMissLog();
    model.clamp_min_log_odds = tree.getClampingThresMinLog();
    model.clamp_max_log_odds = tree.getClampingThresMaxLog();
  }
  void insert(const Eigen::Vector3f& origin, const std::vector<Eigen::Vector3f>& points,
              double max_range) {
    octomap::Pointcloud cloud;
    for (const auto& p : points) cloud.push_back(p[0], p[1], p[2]);
    tree.insertPointCloud(cloud, octomap::point3d(origin[0], origin[1], origin[2]), max_range,
                          false, false);
    std::vector<float> hits(points.size(), tree.getProbHitLog());
    ScanInput scan;
    scan.origin = origin.cast<double>();
    scan.endpoints = points;
    scan.hit_log_odds = hits;
    scan.max_range = max_range;
    map.insertScan(scan, model);
  }
  // Every OctoMap leaf (pruned leaves expanded) matches ours; the counts agree, so neither knows a
  // voxel the other does not.
  void expectSame() {
    std::size_t octomap_voxels = 0, occupied = 0, free = 0;
    for (auto it = tree.begin_leafs(); it != tree.end_leafs(); ++it) {
      const unsigned size = 1u << (16 - it.getDepth());
      octomap_voxels += std::size_t(size) * size * size;
      const octomap::OcTreeKey base = it.getIndexKey();
      for (unsigned x = 0; x < size; ++x)
        for (unsigned y = 0; y < size; ++y)
          for (unsigned z = 0; z < size; ++z) {
            const VoxelKey k = fromOctomap(octomap::OcTreeKey(std::uint16_t(base[0] + x),
                                                              std::uint16_t(base[1] + y),
                                                              std::uint16_t(base[2] + z)));
            const VoxelState s = map.state(k);
            ASSERT_TRUE(s.observed) << k.k[0] << " " << k.k[1] << " " << k.k[2];
            ASSERT_EQ(map.occupancyLogOdds(k), it->getLogOdds());
            const bool occ = tree.isNodeOccupied(*it);
            ASSERT_EQ(s.occupancy == Occupancy::kOccupied, occ);
            occupied += occ;
            free += s.occupancy == Occupancy::kFree;
          }
    }
    EXPECT_EQ(octomap_voxels, map.observedCount());
    EXPECT_GT(occupied, 100u);
    EXPECT_GT(free, 1000u);
  }
};

TEST(MapOctomapParity, OneBoxScanMatchesInsertPointCloud) {
  // OctoMap's binary state (occupied iff P >= 0.5, else free) is ours with both thresholds 0.5.
  MapConfig config;
  config.occupied_threshold = 0.5f;
  config.free_threshold = 0.5f;
  Pair pair(config);
  Rng rng(7);
  const Eigen::Vector3f origin(0.13f, 0.37f, 1.05f);
  // Max range 5: the far walls (up to ~8 m) are cut, so both code paths are exercised.
  pair.insert(origin, boxScan(origin, 2000, rng), 5.0);
  pair.expectSame();
}

TEST(MapOctomapParity, RepeatedScansFromSeveralOriginsMatch) {
  // Default thresholds (P_occ = 0.7); OctoMap's occupancy threshold set to match.
  MapConfig config;
  Pair pair(config);
  pair.tree.setOccupancyThres(0.7);
  Rng rng(11);
  const std::vector<Eigen::Vector3f> origins{
      {0.13f, 0.37f, 1.05f}, {2.0f, 1.2f, 0.4f}, {-2.5f, 3.1f, 2.2f}, {0.13f, 0.37f, 1.05f}};
  for (int round = 0; round < 3; ++round)
    for (const auto& o : origins) pair.insert(o, boxScan(o, 1500, rng), round == 1 ? -1.0 : 6.0);
  pair.expectSame();
}

// ScanInput::free_rays (the fusion.free_stride approximation): the listed rays carve free space,
// every endpoint is marked occupied. OctoMap's own computeUpdate on the listed points (free) and on
// all points (occupied), applied as insertPointCloud applies them, is the expected map, on every
// free-space path.
TEST(MapOctomapParity, FreeRaysCarveOnlyTheirOwnFreeSpace) {
  using Traversal = MapConfig::Traversal;
  for (const Traversal traversal :
       {Traversal::kProjective, Traversal::kBundles, Traversal::kRays, Traversal::kAuto}) {
    for (const bool parallel : {true, false}) {
      MapConfig config;
      config.traversal = traversal;
      config.parallel_fusion = parallel;
      Pair pair(config);
      pair.tree.setOccupancyThres(0.7);
      Rng rng(23);
      for (const Eigen::Vector3f& origin :
           {Eigen::Vector3f(0.13f, 0.37f, 1.05f), Eigen::Vector3f(2.0f, 1.2f, 0.4f)}) {
        const std::vector<Eigen::Vector3f> points = boxScan(origin, 3000, rng);
        octomap::Pointcloud all, listed;
        std::vector<std::uint32_t> free_rays;
        for (std::size_t i = 0; i < points.size(); ++i) {
          all.push_back(points[i][0], points[i][1], points[i][2]);
          if (i % 3 == 0) {
            listed.push_back(points[i][0], points[i][1], points[i][2]);
            free_rays.push_back(std::uint32_t(i));
          }
        }
        const octomap::point3d o(origin[0], origin[1], origin[2]);
        octomap::KeySet free_listed, occupied_listed, free_all, occupied_all;
        pair.tree.computeUpdate(listed, o, free_listed, occupied_listed, 5.0);
        pair.tree.computeUpdate(all, o, free_all, occupied_all, 5.0);
        for (const auto& k : free_listed)
          if (!occupied_all.count(k)) pair.tree.updateNode(k, false);
        for (const auto& k : occupied_all) pair.tree.updateNode(k, true);
        std::vector<float> hits(points.size(), pair.tree.getProbHitLog());
        ScanInput scan;
        scan.origin = origin.cast<double>();
        scan.endpoints = points;
        scan.hit_log_odds = hits;
        scan.max_range = 5.0;
        scan.free_rays = free_rays;
        pair.map.insertScan(scan, pair.model);
        // The approximation is visible: fewer rays carve less free space than all of them.
        EXPECT_LT(free_listed.size(), free_all.size());
      }
      pair.expectSame();
    }
  }
}

// The default traversal (kAuto) walks the rays of a scan with fewer than walk_below of them and
// decides the others' voxels in the image; both are exact, so each matches OctoMap.
TEST(MapOctomapParity, AutoTraversalWalksSparseScansAndBoxesDenseOnes) {
  for (const std::size_t walk_below : {std::size_t(0), std::size_t(1) << 20}) {
    MapConfig config;
    ASSERT_EQ(config.traversal, MapConfig::Traversal::kAuto);
    config.walk_below = walk_below;
    Pair pair(config);
    Rng rng(29);
    const Eigen::Vector3f origin(0.13f, 0.37f, 1.05f);
    pair.insert(origin, boxScan(origin, 4000, rng), 5.0);
    pair.expectSame();
    const FusionProfile& f = pair.map.fusionProfile();
    EXPECT_EQ(f.rays_traced, 4000u);
    if (walk_below == 0)
      EXPECT_GT(f.boxes, 0u);  // every scan has at least 0 rays: the box pass
    else
      EXPECT_EQ(f.boxes, 0u);  // 4000 < walk_below: walked
  }
}

TEST(MapOctomapParity, FreeRaysOutOfOrderAreRefused) {
  SemanticMap map{MapConfig{}};
  const std::vector<Eigen::Vector3f> points{{1.0f, 0.0f, 0.0f}, {2.0f, 0.0f, 0.0f}};
  const std::vector<float> hits(2, 0.85f);
  const std::vector<std::uint32_t> bad{1, 0};
  ScanInput scan;
  scan.endpoints = points;
  scan.hit_log_odds = hits;
  scan.free_rays = bad;
  InverseModel model;
  model.miss_log_odds = -0.4f;
  try {
    map.insertScan(scan, model);
    FAIL() << "accepted free_rays out of order";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("free_rays[1] = 0"), std::string::npos) << e.what();
  }
  EXPECT_EQ(map.observedCount(), 0u);  // nothing was written
}

TEST(MapOctomapParity, ComputeRayKeysMatchesOctomap) {
  octomap::OcTree tree(0.4);
  const KeyCoder coder(0.4);
  Rng rng(3);
  octomap::KeyRay ray;
  std::vector<VoxelKey> ours;
  for (int i = 0; i < 6000; ++i) {
    Eigen::Vector3f a, b;
    for (int c = 0; c < 3; ++c) {
      if (i % 3 == 0) {  // on voxel borders and centres: the tie cases of the traversal
        a[c] = float(0.2 * double(rng.below(80)) - 8.0);
        b[c] = float(0.2 * double(rng.below(80)) - 8.0);
      } else {
        a[c] = float(rng.uniform(-25.0, 25.0));
        b[c] = float(rng.uniform(-25.0, 25.0));
      }
    }
    if (i % 7 == 0) b[1] = a[1];  // axis-parallel in y
    if (i % 5 == 0) {
      // Exact diagonals from a point with equal coordinates: tMax ties between axes, where
      // OctoMap's comparison order decides which neighbour comes next.
      const float c = a[0], d = float(0.4 * double(1 + rng.below(20)));
      a = Eigen::Vector3f(c, c, c);
      b = Eigen::Vector3f(c + d, c + d, i % 10 == 0 ? c + d : c);
    }
    const bool ok_theirs = tree.computeRayKeys(octomap::point3d(a[0], a[1], a[2]),
                                               octomap::point3d(b[0], b[1], b[2]), ray);
    const bool ok_ours = computeRayKeys(coder, a.cast<double>(), b.cast<double>(), ours);
    ASSERT_EQ(ok_ours, ok_theirs);
    ASSERT_EQ(ours.size(), ray.size()) << i;
    std::size_t j = 0;
    for (auto it = ray.begin(); it != ray.end(); ++it, ++j)
      ASSERT_EQ(ours[j], fromOctomap(*it)) << "ray " << i << " key " << j;
  }
}

TEST(MapOctomapParity, OutOfRangeRaysFailLikeOctomap) {
  octomap::OcTree tree(0.4);
  const KeyCoder coder(0.4);
  octomap::KeyRay ray;
  std::vector<VoxelKey> ours;
  const float far = 0.4f * 40000.0f;  // beyond 2^15 voxels
  EXPECT_FALSE(tree.computeRayKeys(octomap::point3d(0, 0, 0), octomap::point3d(far, 0, 0), ray));
  EXPECT_FALSE(computeRayKeys(coder, Vec3(0, 0, 0), Vec3(far, 0, 0), ours));
  EXPECT_TRUE(ours.empty());
  // Same voxel: success, no keys.
  EXPECT_TRUE(computeRayKeys(coder, Vec3(0.1, 0.1, 0.1), Vec3(0.3, 0.3, 0.3), ours));
  EXPECT_TRUE(ours.empty());
}

}  // namespace
}  // namespace nbv
