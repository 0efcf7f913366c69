// The vectorised per-chunk passes of the fusion paths (ray_times.h) against their definitions:
// endKeys against KeyCoder::key and the scalar rule of its flags (random points, voxel faces and
// corners, negative coordinates, the edges of the key space, values that are not finite), and
// inRangeChunk against inRange (points on, just inside and just outside the max range).
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>
#include <vector>

#include "map/ray_times.h"
#include "map/voxel_key.h"

namespace nbv {
namespace {

void expectLikeKeyCoder(const std::vector<Eigen::Vector3f>& points, double resolution,
                        double margin) {
  const KeyCoder coder(resolution);
  const double inverse = 1.0 / resolution;
  for (std::size_t first = 0; first < points.size(); first += kRayChunk) {
    const std::size_t m = std::min(kRayChunk, points.size() - first);
    std::int32_t keys[3][kRayChunk];
    std::uint8_t flags[kRayChunk];
    endKeys(points.data() + first, m, inverse, margin, keys, flags);
    for (std::size_t j = 0; j < m; ++j) {
      const Eigen::Vector3f& p = points[first + j];
      VoxelKey key;
      const bool on_keys = coder.key(p.cast<double>(), key);
      ASSERT_EQ(on_keys, !(flags[j] & kEndOffKeys)) << "point " << p.transpose();
      bool near_face = false;
      for (int a = 0; a < 3; ++a) {
        const double f = inverse * double(p[a]);
        if (std::isfinite(f)) {
          const double fraction = f - std::floor(f);
          near_face = near_face || fraction < margin || fraction > 1.0 - margin;
        }
        if (on_keys) {
          ASSERT_EQ(keys[a][j], int(key.k[a])) << "axis " << a << " " << p.transpose();
        }
      }
      if (on_keys) {
        ASSERT_EQ(near_face, bool(flags[j] & kEndNearFace)) << p.transpose();
      }
    }
  }
}

TEST(EndKeys, EqualKeyCoderOnRandomPoints) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<float> u(-200.0f, 200.0f);
  std::vector<Eigen::Vector3f> points;
  for (int i = 0; i < 5001; ++i) points.emplace_back(u(rng), u(rng), u(rng));  // odd: scalar tail
  for (double res : {0.4, 0.1, 0.3, 1.0}) expectLikeKeyCoder(points, res, 2.5e-4);
}

TEST(EndKeys, EqualKeyCoderOnFacesCornersAndTheKeySpaceEdges) {
  std::vector<Eigen::Vector3f> points;
  const float res = 0.4f;
  for (int k = -40; k <= 40; ++k)
    for (float eps : {0.0f, 1e-6f, -1e-6f, 1e-4f, -1e-4f, 0.2f}) {
      const float x = float(k) * res + eps;
      points.emplace_back(x, -x, x);
      points.emplace_back(std::nextafter(x, 1e9f), std::nextafter(x, -1e9f), 0.0f);
    }
  const float edge = 32768.0f * res;
  for (float x : {edge, -edge, std::nextafter(edge, 0.0f), std::nextafter(-edge, 0.0f),
                  std::nextafter(-edge, -1e9f), 1e12f, -1e12f, 3e38f})
    points.emplace_back(x, 1.0f, -1.0f);
  const float inf = std::numeric_limits<float>::infinity();
  const float nan = std::numeric_limits<float>::quiet_NaN();
  for (float x : {inf, -inf, nan}) {
    points.emplace_back(x, 0.5f, 0.5f);
    points.emplace_back(0.5f, 0.5f, x);
  }
  expectLikeKeyCoder(points, 0.4, 2.5e-4);
  expectLikeKeyCoder(points, 0.4, 0.0);
}

// Points just outside and inside the float path's bands (0.001 of a voxel from a face below 2048
// voxels from 0, 0.01 beyond), near the magnitude where the band changes and at resolutions whose
// inverse float rounds far from the double.
TEST(EndKeys, EqualKeyCoderAtTheEdgesOfTheFloatBands) {
  for (double res : {0.4, 0.1, 0.3, 0.07, 0.013}) {
    std::vector<Eigen::Vector3f> points;
    for (int k : {1, 7, 511, 1000, 2040, 2046, 2047, 2048, 2049, 2100, 39990}) {
      for (double f : {0.0009, 0.00099, 0.001, 0.00101, 0.0011, 0.0015, 0.0099, 0.0101, 0.5,
                       0.9899, 0.9901, 0.9985, 0.99899, 0.999, 0.99901, 0.9991})
        for (int sign : {1, -1}) {
          const float x = float(sign * (k + f) * res);
          points.emplace_back(x, std::nextafter(x, 1e9f), std::nextafter(x, -1e9f));
        }
    }
    // Far from 0 the float product strays up to 0.005 of a voxel, below 2048 voxels up to 2.5e-4:
    // many points near faces there (a narrow band too far out, or a band too narrow below 2048,
    // misplaces some of them).
    std::mt19937 rng(11);
    std::uniform_int_distribution<int> far(2048, 39999);
    std::uniform_real_distribution<double> near_face(-0.004, 0.004);
    std::uniform_int_distribution<int> mid(1000, 2047);
    std::uniform_real_distribution<double> nearer_face(-0.0012, 0.0012);
    for (int i = 0; i < 4000; ++i) {
      const float x = float((far(rng) + near_face(rng)) * res);
      const float y = float((mid(rng) + nearer_face(rng)) * res);
      points.emplace_back(x, -y, 0.5f * float(res));
    }
    expectLikeKeyCoder(points, res, 2.5e-4);
    expectLikeKeyCoder(points, res, 0.0);
    expectLikeKeyCoder(points, res, 0.0006);  // no room for the narrow band: the wide one
  }
}

TEST(InRangeChunk, EqualsInRangeAtTheMaxRange) {
  const Eigen::Vector3f origin(1.3f, -2.1f, 4.05f);
  std::mt19937 rng(11);
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  std::vector<Eigen::Vector3f> points;
  for (double max_range : {20.0, 7.5, 0.4}) {
    points.clear();
    for (int i = 0; i < 3001; ++i) {
      Eigen::Vector3f d(u(rng), u(rng), u(rng));
      if (d.norm() < 1e-3f) continue;
      d.normalize();
      // On the sphere, a few float steps either side, and well inside and outside.
      const float r = float(max_range) * (i % 4 == 0 ? 0.5f : i % 4 == 1 ? 1.5f : 1.0f);
      Eigen::Vector3f p = origin + d * r;
      for (int s = 0; s < (i % 7); ++s) p[i % 3] = std::nextafter(p[i % 3], (i & 8) ? 1e9f : -1e9f);
      points.push_back(p);
    }
    points.push_back(Eigen::Vector3f(std::numeric_limits<float>::quiet_NaN(), 0.0f, 0.0f));
    points.push_back(Eigen::Vector3f(std::numeric_limits<float>::infinity(), 0.0f, 0.0f));
    points.push_back(origin);
    std::size_t inside = 0, outside = 0;
    for (double range : {max_range, -1.0}) {
      for (std::size_t first = 0; first < points.size(); first += kRayChunk) {
        const std::size_t m = std::min(kRayChunk, points.size() - first);
        std::uint8_t in[kRayChunk];
        inRangeChunk(points.data() + first, m, origin, range, in);
        for (std::size_t j = 0; j < m; ++j) {
          const bool expected = inRange(points[first + j], origin, range);
          ASSERT_EQ(bool(in[j]), expected) << points[first + j].transpose() << " range " << range;
          (expected ? inside : outside) += range > 0.0;
        }
      }
    }
    EXPECT_GT(inside, 1000u);  // both sides of the sphere are exercised
    EXPECT_GT(outside, 1000u);
  }
}

}  // namespace
}  // namespace nbv
