// findEndpointRuns (endpoint_runs.h) against its definition, written out ray by ray: KeyCoder::key
// and inRange per ray, a new run wherever the key changes (a ray that drops out ends none), each
// run's sum in ray order folded onto its voxel's entry of the chunk. Random scans with long runs (pixels of one surface), rays out of range, on voxel
// faces, not finite and off the key space; with and without class probabilities.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <map>
#include <optional>
#include <random>
#include <vector>

#include "map/endpoint_runs.h"
#include "map/ray_times.h"
#include "map/voxel_key.h"

namespace nbv {
namespace {

constexpr double kResolution = 0.4;
constexpr int kClasses = 3;

struct Scan {
  Eigen::Vector3f origin{1.3f, -2.1f, 0.7f};
  double max_range = 6.0;
  std::vector<Eigen::Vector3f> points;
  std::vector<float> hits;
  std::vector<float> probs;  // kClasses per point
};

// Runs of a few to a few dozen rays on nearby points, so consecutive rays share voxels as a
// camera's do, plus the awkward cases.
Scan randomScan(std::uint32_t seed, std::size_t n) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(-1.0f, 1.0f), hit(0.2f, 1.5f), unit(0.0f, 1.0f);
  std::uniform_int_distribution<int> length(1, 40), kind(0, 39);
  Scan s;
  while (s.points.size() < n) {
    Eigen::Vector3f p = s.origin + Eigen::Vector3f(u(rng), u(rng), u(rng)) * 7.0f;
    const int awkward = kind(rng);
    if (awkward == 0) p[0] = std::numeric_limits<float>::quiet_NaN();
    if (awkward == 1) p[1] = 1e7f;                                    // off the key space
    if (awkward == 2) p[2] = float(std::round(p[2] / kResolution) * kResolution);  // on a face
    for (int r = length(rng); r > 0 && s.points.size() < n; --r) {
      s.points.push_back(p + Eigen::Vector3f(u(rng), u(rng), u(rng)) * 0.05f);
      s.hits.push_back(hit(rng));
      float sum = 0.0f, q[kClasses];
      for (float& v : q) sum += v = unit(rng) + 0.01f;
      for (float v : q) s.probs.push_back(v / sum);
    }
  }
  return s;
}

// The definition, chunk by chunk: runs of consecutive kept rays in one voxel (a ray that drops
// out ends none; runs never cross a chunk), each summed in ray order, then added in ray order onto
// its voxel's entry of the chunk; entries in order of first appearance.
EndpointRuns definition(const Scan& s, bool semantic, std::size_t chunk) {
  const KeyCoder coder(kResolution);
  EndpointRuns out;
  std::map<std::uint64_t, std::size_t> entry;  // of the current chunk
  struct Run {
    VoxelKey key;
    std::uint32_t count = 0;
    double hits = 0.0;
    double probs[kClasses] = {0.0, 0.0, 0.0};
  };
  std::optional<Run> open;
  auto fold = [&] {
    ++out.runs;
    const auto [it, added] = entry.emplace(open->key.packed(), out.voxels.size());
    if (added) {
      out.voxels.push_back(EndpointVoxel{open->key, 0, 0.0});
      if (semantic) out.probs.resize(out.probs.size() + kClasses, 0.0);
    }
    EndpointVoxel& v = out.voxels[it->second];
    v.count += open->count;
    v.hits += open->hits;
    if (semantic)
      for (int k = 0; k < kClasses; ++k) out.probs[it->second * kClasses + k] += open->probs[k];
    open.reset();
  };
  for (std::size_t i = 0; i < s.points.size(); ++i) {
    if (i % chunk == 0) {
      if (open) fold();
      entry.clear();
    }
    VoxelKey key;
    if (!coder.key(s.points[i].cast<double>(), key) ||
        !inRange(s.points[i], s.origin, s.max_range)) {
      continue;  // a dropped ray does not end the run: the next ray may continue it
    }
    if (open && !(open->key == key)) fold();
    if (!open) open = Run{key};
    open->hits += double(s.hits[i]);
    ++open->count;
    if (semantic)
      for (int k = 0; k < kClasses; ++k) open->probs[k] += double(s.probs[i * kClasses + k]);
  }
  if (open) fold();
  return out;
}

// OctoMap's range test of every ray (the map computes it with inRangeChunk, which
// map_ray_chunk_test holds to inRange).
std::vector<std::uint8_t> rangeTests(const Scan& s) {
  std::vector<std::uint8_t> in(s.points.size());
  for (std::size_t i = 0; i < s.points.size(); ++i)
    in[i] = inRange(s.points[i], s.origin, s.max_range);
  return in;
}

EndpointRuns chunked(const Scan& s, bool semantic) {
  EndpointRuns all, part;
  const std::vector<std::uint8_t> in = rangeTests(s);
  for (std::size_t first = 0; first < s.points.size(); first += kEndpointChunk) {
    const std::size_t last = std::min(s.points.size(), first + kEndpointChunk);
    findEndpointRuns(s.points, first, last, in.data() + first, s.hits,
                     semantic ? std::span<const float>(s.probs) : std::span<const float>(),
                     semantic ? kClasses : 0, 1.0 / kResolution, part);
    all.voxels.insert(all.voxels.end(), part.voxels.begin(), part.voxels.end());
    all.probs.insert(all.probs.end(), part.probs.begin(), part.probs.end());
    all.runs += part.runs;
  }
  return all;
}

void expectSame(const EndpointRuns& want, const EndpointRuns& got) {
  ASSERT_EQ(want.runs, got.runs);
  ASSERT_EQ(want.voxels.size(), got.voxels.size());
  for (std::size_t q = 0; q < want.voxels.size(); ++q) {
    ASSERT_TRUE(want.voxels[q].key == got.voxels[q].key) << "voxel " << q;
    ASSERT_EQ(want.voxels[q].count, got.voxels[q].count) << "voxel " << q;
    ASSERT_EQ(want.voxels[q].hits, got.voxels[q].hits) << "voxel " << q;  // same order: bit for bit
  }
  ASSERT_EQ(want.probs, got.probs);
}

TEST(EndpointRuns, MatchTheDefinitionRayByRay) {
  for (std::uint32_t seed = 1; seed <= 4; ++seed) {
    const Scan s = randomScan(seed, 3 * kEndpointChunk + 777);
    const EndpointRuns want = definition(s, false, kEndpointChunk);
    // The scan must exercise what the test is about: long runs, voxels that several runs of a
    // chunk end in, and rays that drop out.
    ASSERT_GT(want.voxels.size(), 100u);
    ASSERT_LT(want.runs * 4, s.points.size());
    ASSERT_LT(want.voxels.size() + 50, want.runs);
    std::size_t kept = 0;
    for (const EndpointVoxel& v : want.voxels) kept += v.count;
    ASSERT_LT(kept, s.points.size());
    expectSame(want, chunked(s, false));
  }
}

TEST(EndpointRuns, SumClassProbabilitiesPerVoxel) {
  const Scan s = randomScan(11, 2 * kEndpointChunk + 5);
  const EndpointRuns want = definition(s, true, kEndpointChunk);
  ASSERT_EQ(want.probs.size(), want.voxels.size() * kClasses);
  expectSame(want, chunked(s, true));
}

TEST(EndpointRuns, EmptyAndAllOutOfRange) {
  Scan s = randomScan(5, 300);
  std::vector<std::uint8_t> in = rangeTests(s);
  EndpointRuns out;
  out.voxels.push_back(EndpointVoxel{});  // stale content must go
  out.runs = 3;
  findEndpointRuns(s.points, 0, 0, in.data(), s.hits, {}, 0, 1.0 / kResolution, out);
  EXPECT_TRUE(out.voxels.empty());
  EXPECT_EQ(out.runs, 0u);
  s.max_range = 0.0;  // nothing is in range except a point at the origin itself
  in = rangeTests(s);
  findEndpointRuns(s.points, 0, s.points.size(), in.data(), s.hits, {}, 0, 1.0 / kResolution,
                   out);
  EXPECT_TRUE(out.voxels.empty());
}

}  // namespace
}  // namespace nbv
