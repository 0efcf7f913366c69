// One-ray and repeated updates of the semantic map with closed-form expectations: occupancy
// log-odds, clamping, semantic posterior against the pivot, counts, and the .ot / .ply exports.
#include <gtest/gtest.h>
#include <octomap/ColorOcTree.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "map/log_odds.h"
#include "map/semantic_map.h"

namespace nbv {
namespace {

constexpr std::uint16_t kZero = KeyCoder::kMaxValue;  // key of the voxel [0, res) on an axis

ClassSet withPivot(int pivot) {
  ClassSet c = paperClasses();
  c.pivot = pivot;
  return c;
}

InverseModel hornung() {
  InverseModel m;
  m.name = "hornung";
  m.miss_log_odds = float(logOdds(0.4));
  m.clamp_min_log_odds = float(logOdds(0.1192));
  m.clamp_max_log_odds = float(logOdds(0.971));
  return m;
}

const float kHit = float(logOdds(0.7));

// The single ray of the tests: along +x from (0.2, 0.2, 0.2) to (2.2, 0.2, 0.2), res 0.4.
struct OneRay {
  std::vector<Eigen::Vector3f> points{Eigen::Vector3f(2.2f, 0.2f, 0.2f)};
  std::vector<float> hits{kHit};
  std::vector<float> probs;
  ScanInput scan(const std::vector<float>* p = nullptr) {
    ScanInput s;
    s.origin = Vec3(0.2, 0.2, 0.2);
    s.endpoints = points;
    s.hit_log_odds = hits;
    if (p) s.class_probs = *p;
    return s;
  }
};

VoxelKey key(int dx, int dy = 0, int dz = 0) {
  VoxelKey k;
  k.k[0] = std::uint16_t(kZero + dx);
  k.k[1] = std::uint16_t(kZero + dy);
  k.k[2] = std::uint16_t(kZero + dz);
  return k;
}

std::string tempPath(const std::string& name) {
  return (std::filesystem::temp_directory_path() /
          ("nbv_map_test_" + std::to_string(::getpid()) + "_" + name))
      .string();
}

TEST(MapUpdate, OneRayFreesCrossedVoxelsAndHitsTheEnd) {
  MapConfig config;
  config.classes = paperClasses();
  SemanticMap map(config);
  OneRay ray;
  map.insertScan(ray.scan(), hornung());

  EXPECT_EQ(map.revision(), 1u);
  EXPECT_EQ(map.observedCount(), 6u);
  for (int x = 0; x < 5; ++x) {
    const VoxelState s = map.state(key(x));
    EXPECT_TRUE(s.observed) << x;
    EXPECT_EQ(map.occupancyLogOdds(key(x)), float(logOdds(0.4))) << x;
    EXPECT_EQ(s.occupancy, Occupancy::kFree) << x;
    EXPECT_NEAR(s.p_occupied, 0.4f, 1e-6f);
    EXPECT_EQ(s.label, kNoLabel);
  }
  const VoxelState end = map.state(key(5));
  EXPECT_EQ(map.occupancyLogOdds(key(5)), kHit);
  // P_hit = P_occ = 0.7: one hit marks a voxel occupied, as OctoMap's isNodeOccupied (>=).
  EXPECT_EQ(end.occupancy, Occupancy::kOccupied);
  EXPECT_NEAR(end.p_occupied, 0.7f, 1e-6f);
  // Neighbours and the voxel beyond the end stay unknown at the prior.
  for (const VoxelKey& k : {key(6), key(-1), key(2, 1), key(2, 0, -1)}) {
    const VoxelState s = map.state(k);
    EXPECT_FALSE(s.observed);
    EXPECT_EQ(s.occupancy, Occupancy::kUnknown);
    EXPECT_EQ(s.p_occupied, 0.5f);
    EXPECT_EQ(map.occupancyLogOdds(k), 0.0f);
  }
}

TEST(MapUpdate, MaxRangeCutsTheRayAndSkipsTheEndpoint) {
  MapConfig config;
  SemanticMap map(config);
  OneRay ray;
  ScanInput scan = ray.scan();
  scan.max_range = 1.1;  // cut at x = 1.3, inside voxel 3
  map.insertScan(scan, hornung());
  for (int x = 0; x < 3; ++x) EXPECT_EQ(map.state(key(x)).occupancy, Occupancy::kFree) << x;
  // OctoMap's computeUpdate frees the voxels before the cut point only.
  for (int x = 3; x <= 5; ++x) EXPECT_FALSE(map.state(key(x)).observed) << x;
  EXPECT_EQ(map.observedCount(), 3u);
}

TEST(MapUpdate, EachVoxelUpdatesOncePerScan) {
  MapConfig config;
  SemanticMap map(config);
  // Three rays ending in the same voxel with different hit log-odds: one update with their mean.
  std::vector<Eigen::Vector3f> pts{{2.2f, 0.2f, 0.2f}, {2.3f, 0.25f, 0.2f}, {2.25f, 0.3f, 0.3f}};
  std::vector<float> hits{0.5f, 1.0f, 1.5f};
  ScanInput scan;
  scan.origin = Vec3(0.2, 0.2, 0.2);
  scan.endpoints = pts;
  scan.hit_log_odds = hits;
  map.insertScan(scan, hornung());
  EXPECT_FLOAT_EQ(map.occupancyLogOdds(key(5)), 1.0f);
  // Free voxels crossed by all three rays are updated once.
  EXPECT_EQ(map.occupancyLogOdds(key(1)), float(logOdds(0.4)));
}

TEST(MapUpdate, RepeatedScansSaturateAtTheClampBounds) {
  MapConfig config;
  SemanticMap map(config);
  OneRay ray;
  const InverseModel model = hornung();
  float free_expected = 0.0f, hit_expected = 0.0f;
  for (int n = 1; n <= 12; ++n) {
    map.insertScan(ray.scan(), model);
    free_expected = clampValue(free_expected + model.miss_log_odds, model.clamp_min_log_odds,
                               model.clamp_max_log_odds);
    hit_expected =
        clampValue(hit_expected + kHit, model.clamp_min_log_odds, model.clamp_max_log_odds);
    EXPECT_EQ(map.occupancyLogOdds(key(2)), free_expected) << n;
    EXPECT_EQ(map.occupancyLogOdds(key(5)), hit_expected) << n;
  }
  // -0.405 * 5 < -2.00003 and 0.847 * 5 > 3.511: both are at their bounds exactly.
  EXPECT_EQ(map.occupancyLogOdds(key(2)), model.clamp_min_log_odds);
  EXPECT_EQ(map.occupancyLogOdds(key(5)), model.clamp_max_log_odds);
  EXPECT_EQ(map.revision(), 12u);
  EXPECT_EQ(map.observedCount(), 6u);
}

// After n identical observations p, entry k against the most likely class m is
// n * log(p_k / p_m), floored at -clamp (the clamp is relative to the largest entry).
TEST(MapUpdate, RepeatedSemanticObservationsGiveTheClosedFormPosterior) {
  MapConfig config;
  config.classes = withPivot(0);
  config.semantic_clamp = 10.0f;
  SemanticMap map(config);
  OneRay ray;
  const std::vector<float> p{0.1f, 0.2f, 0.6f, 0.05f, 0.05f};
  std::vector<float> probs(5);
  for (int n = 1; n <= 20; ++n) {
    map.insertScan(ray.scan(&p), hornung());
    ASSERT_TRUE(map.classProbabilities(key(5), probs));
    double entries[5], total = 0.0;
    for (int k = 0; k < 5; ++k)
      entries[k] = std::max(n * std::log(double(p[k]) / double(p[2])), -10.0);
    for (double& e : entries) total += (e = std::exp(e));
    for (int k = 0; k < 5; ++k) EXPECT_NEAR(probs[k], entries[k] / total, 2e-5) << n << " " << k;
    // The most likely class is never lost to a tie, however many observations.
    EXPECT_EQ(map.state(key(5)).label, 2) << n;
    // Before any clamp (Harbor wall reaches the floor at n = 5), the posterior is
    // p_k^n / sum_j p_j^n.
    if (n <= 4) {
      double z = 0.0;
      for (float q : p) z += std::pow(double(q), n);
      for (int k = 0; k < 5; ++k) EXPECT_NEAR(probs[k], std::pow(double(p[k]), n) / z, 2e-5);
    }
    // Sky (log 3 below Vessel per scan) is still above the floor for n <= 9, so it stays ahead of
    // Unknown until both reach it.
    if (n <= 9) {
      EXPECT_GT(probs[1], probs[0]) << n;
    }
  }
  // After 20 scans every other class sits at the floor: e^-10 of Vessel, tied among themselves.
  EXPECT_NEAR(probs[0] / probs[2], std::exp(-10.0), std::exp(-10.0) * 1e-4);
  EXPECT_NEAR(probs[1] / probs[0], 1.0, 1e-5);
  EXPECT_NEAR(probs[4] / probs[0], 1.0, 1e-5);
  // Free voxels get no semantic update.
  EXPECT_EQ(map.state(key(2)).label, kNoLabel);
  ASSERT_TRUE(map.classProbabilities(key(2), probs));
  for (float q : probs) EXPECT_FLOAT_EQ(q, 0.2f);
  // Unobserved voxels: false and uniform.
  EXPECT_FALSE(map.classProbabilities(key(9), probs));
  for (float q : probs) EXPECT_FLOAT_EQ(q, 0.2f);
}

TEST(MapUpdate, PivotChoiceDoesNotChangeClassProbabilities) {
  const std::vector<std::vector<float>> observations{{0.1f, 0.2f, 0.6f, 0.05f, 0.05f},
                                                     {0.3f, 0.1f, 0.4f, 0.1f, 0.1f},
                                                     {0.2f, 0.2f, 0.2f, 0.3f, 0.1f}};
  std::vector<std::vector<float>> results;
  for (int pivot : {0, 2, 4}) {
    MapConfig config;
    config.classes = withPivot(pivot);
    SemanticMap map(config);
    OneRay ray;
    for (const auto& p : observations) map.insertScan(ray.scan(&p), hornung());
    std::vector<float> probs(5);
    ASSERT_TRUE(map.classProbabilities(key(5), probs));
    results.push_back(probs);
  }
  // Independent of the pivot: the product of the observations, normalised.
  double prod[5], z = 0.0;
  for (int k = 0; k < 5; ++k) {
    prod[k] = 1.0;
    for (const auto& p : observations) prod[k] *= p[k];
    z += prod[k];
  }
  for (const auto& r : results)
    for (int k = 0; k < 5; ++k) EXPECT_NEAR(r[k], prod[k] / z, 1e-6) << k;
}

// With the clamp active (many confident, conflicting observations), the distribution still does
// not depend on the pivot and the most likely class keeps the lead.
TEST(MapUpdate, PivotChoiceDoesNotMatterUnderClamping) {
  const std::vector<std::vector<float>> observations{{0.01f, 0.02f, 0.9f, 0.05f, 0.02f},
                                                     {0.01f, 0.3f, 0.6f, 0.08f, 0.01f},
                                                     {0.7f, 0.1f, 0.1f, 0.05f, 0.05f}};
  std::vector<std::vector<float>> results;
  for (int pivot : {0, 1, 2, 4}) {
    MapConfig config;
    config.classes = withPivot(pivot);
    config.semantic_clamp = 6.0f;
    SemanticMap map(config);
    OneRay ray;
    for (int round = 0; round < 4; ++round)
      for (const auto& p : observations) map.insertScan(ray.scan(&p), hornung());
    std::vector<float> probs(5);
    ASSERT_TRUE(map.classProbabilities(key(5), probs));
    EXPECT_EQ(map.state(key(5)).label, 2) << pivot;
    // Every entry lies within the clamp of the largest.
    for (float q : probs) EXPECT_GE(std::log(q / probs[2]), -6.0f - 1e-4f) << pivot;
    results.push_back(probs);
  }
  for (std::size_t r = 1; r < results.size(); ++r)
    for (int k = 0; k < 5; ++k) EXPECT_NEAR(results[r][k], results[0][k], 1e-5) << r << " " << k;
}

TEST(MapUpdate, ZeroProbabilitiesStayFinite) {
  MapConfig config;
  config.classes = withPivot(0);
  SemanticMap map(config);
  OneRay ray;
  const std::vector<float> p{0.0f, 0.0f, 1.0f, 0.0f, 0.0f};
  map.insertScan(ray.scan(&p), hornung());
  std::vector<float> probs(5);
  ASSERT_TRUE(map.classProbabilities(key(5), probs));
  for (float q : probs) EXPECT_TRUE(std::isfinite(q));
  EXPECT_GT(probs[2], 0.999f);
  EXPECT_EQ(map.state(key(5)).label, 2);
}

TEST(MapUpdate, CountsWithinBounds) {
  MapConfig config;
  SemanticMap map(config);
  OneRay ray;
  map.insertScan(ray.scan(), hornung());

  // Exactly the ray's voxels (centres x = 0.2 .. 2.2, y = z = 0.2).
  Bounds tight{Vec3(0.0, 0.0, 0.0), Vec3(2.4, 0.4, 0.4)};
  MapCounts c = map.counts(tight);
  EXPECT_EQ(c.occupied, 1u);
  EXPECT_EQ(c.free, 5u);
  EXPECT_EQ(c.unknown, 0u);
  EXPECT_NEAR(c.entropy_binary, 5 * entropyBinary(0.4) + entropyBinary(0.7), 1e-6);
  EXPECT_NEAR(c.entropy_paper, 5 * entropyPaper(0.4) + entropyPaper(0.7), 1e-6);

  // 7 x 2 x 1 centres: x = -0.2 .. 2.2, y = 0.2, 0.6; 8 never observed.
  Bounds wide{Vec3(-0.4, 0.0, 0.0), Vec3(2.4, 0.8, 0.4)};
  c = map.counts(wide);
  EXPECT_EQ(c.occupied, 1u);
  EXPECT_EQ(c.free, 5u);
  EXPECT_EQ(c.unknown, 8u);
  EXPECT_NEAR(c.entropy_binary, 5 * entropyBinary(0.4) + entropyBinary(0.7) + 8 * std::log(2.0),
              1e-6);
  EXPECT_NEAR(c.entropy_paper, 5 * entropyPaper(0.4) + entropyPaper(0.7) + 8 * 0.5 * std::log(2.0),
              1e-6);

  // Centres on the bounds count (Bounds::contains is inclusive); x = 0.6 .. 1.8 here.
  Bounds edges{Vec3(0.6, 0.2, 0.2), Vec3(1.8, 0.2, 0.2)};
  c = map.counts(edges);
  EXPECT_EQ(c.free, 4u);
  EXPECT_EQ(c.occupied + c.unknown, 0u);

  // Bounds holding no centre.
  c = map.counts(Bounds{Vec3(0.3, 0.3, 0.3), Vec3(0.5, 0.5, 0.5)});
  EXPECT_EQ(c.occupied + c.free + c.unknown, 0u);
  EXPECT_EQ(c.entropy_binary, 0.0);
}

// One hit then one miss on voxel 2 along +x: L = logodds(0.7) + logodds(0.4) = 0.44, P = 0.61,
// between the free (0.5) and occupied (0.7) thresholds; voxels 0, 1, 3, 4 free, 5 occupied.
SemanticMap hitThenMiss() {
  SemanticMap map{MapConfig{}};
  std::vector<Eigen::Vector3f> first{{1.0f, 0.2f, 0.2f}}, second{{2.2f, 0.2f, 0.2f}};
  std::vector<float> hit{kHit};
  ScanInput s;
  s.origin = Vec3(0.2, 0.2, 0.2);
  s.hit_log_odds = hit;
  s.endpoints = first;
  map.insertScan(s, hornung());
  s.endpoints = second;
  map.insertScan(s, hornung());
  return map;
}

TEST(MapUpdate, UncertainObservedVoxelsCountAsUnknown) {
  const SemanticMap map = hitThenMiss();
  const VoxelState v = map.state(key(2));
  EXPECT_TRUE(v.observed);
  EXPECT_EQ(v.occupancy, Occupancy::kUnknown);
  EXPECT_NEAR(v.p_occupied, probability(logOdds(0.7) + logOdds(0.4)), 1e-6);
  MapCounts c = map.counts(Bounds{Vec3(0.0, 0.0, 0.0), Vec3(2.4, 0.4, 0.4)});
  EXPECT_EQ(c.unknown, 1u);
  EXPECT_EQ(c.free, 4u);
  EXPECT_EQ(c.occupied, 1u);
}

// A block view reads every voxel of its block as state() and occupancyLogOdds() do: free,
// occupied, observed but uncertain, unobserved in an existing block, and a block never touched.
TEST(MapUpdate, BlockViewReadsLikeThePerVoxelQueries) {
  const SemanticMap map = hitThenMiss();
  int seen[3] = {0, 0, 0};
  for (int bx : {0, -8}) {  // the ray's block and one no ray touched
    const SemanticMap::BlockView view = map.blockView(key(bx));
    for (int x = 0; x < 8; ++x)
      for (int y = 0; y < 8; ++y)
        for (int z = 0; z < 8; ++z) {
          const VoxelKey k = key(bx + x, y, z);
          ASSERT_EQ(view.occupancy(k), map.state(k).occupancy) << bx + x << " " << y << " " << z;
          ASSERT_EQ(view.logOdds(k), map.occupancyLogOdds(k));
          ++seen[int(map.state(k).occupancy)];
        }
  }
  // Every state occurs (the free ray voxels, the occupied end, the uncertain voxel 2, unknowns).
  EXPECT_GT(seen[0] * seen[1] * seen[2], 0);
}

TEST(MapUpdate, ForEachObservedVisitsEveryObservedVoxel) {
  MapConfig config;
  SemanticMap map(config);
  OneRay ray;
  map.insertScan(ray.scan(), hornung());
  int occupied = 0, free = 0;
  map.forEachObserved([&](const VoxelKey& k, const VoxelState& s) {
    EXPECT_EQ(k.k[1], kZero);
    EXPECT_EQ(k.k[2], kZero);
    occupied += s.occupancy == Occupancy::kOccupied;
    free += s.occupancy == Occupancy::kFree;
  });
  EXPECT_EQ(occupied, 1);
  EXPECT_EQ(free, 5);
}

TEST(MapUpdate, RejectsMismatchedInput) {
  MapConfig config;
  config.classes = paperClasses();
  SemanticMap map(config);
  OneRay ray;
  ScanInput s = ray.scan();
  std::vector<float> none;
  s.hit_log_odds = none;
  EXPECT_THROW(map.insertScan(s, hornung()), std::invalid_argument);
  std::vector<float> three{0.2f, 0.3f, 0.5f};
  EXPECT_THROW(map.insertScan(ray.scan(&three), hornung()), std::invalid_argument);
  MapConfig bad;
  bad.resolution = 0.0;
  EXPECT_THROW(SemanticMap{bad}, std::invalid_argument);
  bad = MapConfig{};
  bad.classes = withPivot(7);
  EXPECT_THROW(SemanticMap{bad}, std::invalid_argument);
}

std::vector<Eigen::Vector3f> paperColours() {
  return {{0.5f, 0.5f, 0.5f},
          {0.5f, 0.7f, 1.0f},
          {0.4f, 0.3f, 0.2f},
          {1.0f, 0.0f, 0.0f},
          {0.0f, 0.0f, 1.0f}};
}

TEST(MapUpdate, OtRoundTripKeepsKeysValuesAndColours) {
  MapConfig config;
  config.classes = paperClasses();
  SemanticMap map(config);
  OneRay ray;
  const std::vector<float> p{0.1f, 0.2f, 0.1f, 0.5f, 0.1f};  // Vessel: red
  map.insertScan(ray.scan(&p), hornung());
  map.insertScan(ray.scan(&p), hornung());
  const std::string path = tempPath("map.ot");
  map.writeOt(path, paperColours());

  std::unique_ptr<octomap::AbstractOcTree> tree(octomap::AbstractOcTree::read(path));
  ASSERT_TRUE(tree);
  auto* color = dynamic_cast<octomap::ColorOcTree*>(tree.get());
  ASSERT_NE(color, nullptr) << tree->getTreeType();
  EXPECT_DOUBLE_EQ(color->getResolution(), 0.4);
  color->setOccupancyThres(0.7);
  std::size_t leaves = 0, occupied = 0;
  for (auto it = color->begin_leafs(); it != color->end_leafs(); ++it) {
    ++leaves;
    ASSERT_EQ(it.getDepth(), 16u);  // unpruned
    const octomap::OcTreeKey k = it.getKey();
    VoxelKey ours;
    ours.k[0] = k[0], ours.k[1] = k[1], ours.k[2] = k[2];
    const VoxelState s = map.state(ours);
    ASSERT_TRUE(s.observed);
    EXPECT_EQ(it->getLogOdds(), map.occupancyLogOdds(ours));
    EXPECT_EQ(color->isNodeOccupied(*it), s.occupancy == Occupancy::kOccupied);
    if (s.occupancy == Occupancy::kOccupied) {
      ++occupied;
      EXPECT_EQ(it->getColor(), octomap::ColorOcTreeNode::Color(255, 0, 0));
    } else {
      EXPECT_EQ(it->getColor(), octomap::ColorOcTreeNode::Color(128, 128, 128));
    }
  }
  EXPECT_EQ(leaves, map.observedCount());
  EXPECT_EQ(occupied, 1u);
  std::filesystem::remove(path);
  EXPECT_THROW(map.writeOt(path, {{1.0f, 0.0f, 0.0f}}), std::invalid_argument);
}

TEST(MapUpdate, PlyHasHeaderAndOneRowPerOccupiedVoxel) {
  MapConfig config;
  config.classes = paperClasses();
  SemanticMap map(config);
  // Two rays ending in different voxels, labelled Vessel and Floor.
  std::vector<Eigen::Vector3f> pts{{2.2f, 0.2f, 0.2f}, {0.2f, 2.2f, 0.2f}};
  std::vector<float> hits{kHit, kHit};
  std::vector<float> probs{0.1f, 0.1f, 0.1f, 0.6f, 0.1f, 0.1f, 0.1f, 0.6f, 0.1f, 0.1f};
  ScanInput s;
  s.origin = Vec3(0.2, 0.2, 0.2);
  s.endpoints = pts;
  s.hit_log_odds = hits;
  s.class_probs = probs;
  map.insertScan(s, hornung());
  const std::string path = tempPath("map.ply");
  map.writePly(path, paperColours());

  std::ifstream in(path);
  std::stringstream text;
  text << in.rdbuf();
  const std::string header =
      "ply\nformat ascii 1.0\ncomment nbv-bench semantic map, occupied voxel centres\n"
      "element vertex 2\nproperty float x\nproperty float y\nproperty float z\n"
      "property uchar red\nproperty uchar green\nproperty uchar blue\n"
      "property int scalar_label\nproperty float scalar_confidence\n"
      "property float scalar_entropy\nend_header\n";
  const std::string all = text.str();
  ASSERT_EQ(all.substr(0, header.size()), header);
  std::istringstream rows(all.substr(header.size()));
  std::string line;
  std::vector<std::string> lines;
  while (std::getline(rows, line)) lines.push_back(line);
  ASSERT_EQ(lines.size(), 2u);
  std::sort(lines.begin(), lines.end());
  EXPECT_EQ(lines[0].substr(0, 24), "0.2 2.2 0.2 102 77 51 2 ");
  EXPECT_EQ(lines[1].substr(0, 22), "2.2 0.2 0.2 255 0 0 3 ");
  // One observation: confidence is its top probability, entropy its Shannon entropy.
  const double entropy = -(0.6 * std::log(0.6) + 4 * 0.1 * std::log(0.1));
  for (const std::string& l : lines) {
    std::istringstream row(l);
    double x, y, z, confidence, h;
    int r, g, b, label;
    row >> x >> y >> z >> r >> g >> b >> label >> confidence >> h;
    ASSERT_TRUE(bool(row)) << l;
    EXPECT_NEAR(confidence, 0.6, 1e-6) << l;
    EXPECT_NEAR(h, entropy, 1e-5) << l;
  }
  std::filesystem::remove(path);
}

TEST(MapUpdate, SurfaceComparisonAndPerVoxelQueries) {
  MapConfig config;
  config.classes = paperClasses();
  SemanticMap map(config);
  OneRay ray;
  const std::vector<float> p{0.1f, 0.1f, 0.6f, 0.1f, 0.1f};
  map.insertScan(ray.scan(&p), hornung());
  // key(5) is the endpoint (occupied, Vessel), key(2) free, key(9) never seen.
  const std::vector<VoxelKey> surface{key(5), key(2), key(9)};
  const SurfaceMatch vessel = map.compareSurface(surface, 2);
  EXPECT_EQ(vessel.surface, 3u);
  EXPECT_EQ(vessel.occupied, 1u);
  EXPECT_EQ(vessel.labelled, 1u);
  EXPECT_EQ(map.compareSurface(surface, 3).labelled, 0u);
  EXPECT_NEAR(map.occupancyProbability(key(5)), 0.7, 1e-6);
  EXPECT_NEAR(map.occupancyProbability(key(2)), 0.4, 1e-6);
  EXPECT_EQ(map.occupancyProbability(key(9)), 0.5);
  EXPECT_NEAR(map.classEntropy(key(5)), -(0.6 * std::log(0.6) + 0.4 * std::log(0.1)), 1e-5);
  EXPECT_NEAR(map.classEntropy(key(9)), std::log(5.0), 1e-6);
}

TEST(MapUpdate, NbvmapRoundTripRestoresEveryVoxel) {
  MapConfig config;
  config.classes = withPivot(2);
  config.semantic_clamp = 7.5f;
  config.resolution = 0.25;
  SemanticMap map(config);
  std::vector<Eigen::Vector3f> pts{{2.2f, 0.2f, 0.2f}, {0.2f, 2.2f, 0.2f}, {-1.3f, 0.7f, 3.1f}};
  std::vector<float> hits{kHit, kHit, kHit};
  std::vector<float> probs{0.1f, 0.1f, 0.1f, 0.6f, 0.1f, 0.1f, 0.1f, 0.6f,
                           0.1f, 0.1f, 0.3f, 0.3f, 0.2f, 0.1f, 0.1f};
  ScanInput s;
  s.origin = Vec3(0.2, 0.2, 0.2);
  s.endpoints = pts;
  s.hit_log_odds = hits;
  s.class_probs = probs;
  map.insertScan(s, hornung());
  s.class_probs = {};
  map.insertScan(s, hornung());  // occupancy only: semantic entries stay as they are
  const std::string path = tempPath("map.nbvmap");
  map.write(path);
  const SemanticMap back = SemanticMap::read(path);
  EXPECT_EQ(back.config().resolution, 0.25);
  EXPECT_EQ(back.config().semantic_clamp, 7.5f);
  EXPECT_EQ(back.config().classes.names, config.classes.names);
  EXPECT_EQ(back.config().classes.pivot, 2);
  EXPECT_EQ(back.revision(), map.revision());
  ASSERT_EQ(back.observedCount(), map.observedCount());
  std::size_t visited = 0;
  std::vector<float> a(5), b(5);
  map.forEachObserved([&](const VoxelKey& key, const VoxelState& st) {
    ++visited;
    const VoxelState bt = back.state(key);
    EXPECT_TRUE(bt.observed);
    EXPECT_EQ(bt.occupancy, st.occupancy);
    EXPECT_EQ(bt.label, st.label);
    EXPECT_EQ(back.occupancyLogOdds(key), map.occupancyLogOdds(key));
    map.classProbabilities(key, a);
    back.classProbabilities(key, b);
    EXPECT_EQ(a, b);
  });
  EXPECT_EQ(visited, map.observedCount());
  // A corrupt or foreign file is refused with a message.
  {
    std::ofstream bad(path, std::ios::binary | std::ios::trunc);
    bad << "ply\n";
  }
  EXPECT_THROW(SemanticMap::read(path), std::runtime_error);
  std::filesystem::remove(path);
}

}  // namespace
}  // namespace nbv
