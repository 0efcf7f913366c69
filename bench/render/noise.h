// Procedural noise for textures: integer hashing and a fixed hashed lattice, so a pixel's colour
// depends only on its world point and the seed, never on thread count or tile order. Value noise
// (style A's texture family) and gradient noise (style B's), both returning values in [0, 1].
// Header-only and inline because it runs per pixel in the renderer's inner loop.
#pragma once

#include <cstdint>

namespace nbv::noise {

// floor() for the moderate coordinates of a scene, without a libm call.
inline int floorInt(float x) {
  const int i = int(x);
  return i - int(x < float(i));
}

// A 2D lattice hash (a lowbias32-style integer finaliser over a linear mix of the coordinates).
inline std::uint32_t hash(int x, int y, std::uint32_t seed) {
  std::uint32_t h = seed ^ (std::uint32_t(x) * 0x8da6b343u) ^ (std::uint32_t(y) * 0xd8163841u);
  h ^= h >> 16;
  h *= 0x7feb352du;
  h ^= h >> 15;
  h *= 0x846ca68bu;
  h ^= h >> 16;
  return h;
}

// Hash mapped to [0, 1).
inline float unit(std::uint32_t h) { return float(h >> 8) * (1.0f / 16777216.0f); }

inline float lerp(float a, float b, float t) { return a + (b - a) * t; }
inline float smooth(float t) { return t * t * (3.0f - 2.0f * t); }
inline float smoothstep(float lo, float hi, float x) {
  // A product, not a quotient: with literal bounds the reciprocal folds to a constant.
  const float t = x <= lo ? 0.0f : x >= hi ? 1.0f : (x - lo) * (1.0f / (hi - lo));
  return smooth(t);
}
inline float clamp01(float v) { return v < 0.0f ? 0.0f : v > 1.0f ? 1.0f : v; }

// A fixed 256 x 256 lattice of hashed bytes, built once: looking values up is several times
// cheaper than hashing four lattice points per sample, and texture cost is most of an RGB pixel's.
// Seeds shift the sample point instead of changing the lattice, so the period (256 cells, tens
// to hundreds of metres at texture frequencies) is never visible in one view.
inline const std::uint8_t* lattice() {
  static const auto* table = [] {
    static std::uint8_t t[256 * 256];
    for (int y = 0; y < 256; ++y)
      for (int x = 0; x < 256; ++x) t[y * 256 + x] = std::uint8_t(hash(x, y, 0x5eedu) >> 24);
    return t;
  }();
  return table;
}

// Where a seed's noise samples the lattice. Computed once per mesh and texture layer, not per
// sample; seeds that differ in low bits (seed + 1, seed + 2) still land far apart.
struct Offset {
  float x = 0.0f, y = 0.0f;
};
inline Offset offsetOf(std::uint32_t seed) {
  const std::uint32_t s = hash(int(seed), int(seed >> 16), 0x0ff5e7u);
  return {float(s & 1023u) * 0.618034f, float((s >> 10) & 1023u) * 0.618034f};
}

// Bilinear interpolation of lattice values with a smoothstep fade: [0, 1].
inline float value(float x, float y, Offset o) {
  x += o.x;
  y += o.y;
  const int ix = floorInt(x), iy = floorInt(y);
  const float fx = smooth(x - float(ix)), fy = smooth(y - float(iy));
  const std::uint8_t* t = lattice();
  const int x0 = ix & 255, x1 = (ix + 1) & 255, y0 = (iy & 255) << 8, y1 = ((iy + 1) & 255) << 8;
  const float a = t[y0 + x0], b = t[y0 + x1], c = t[y1 + x0], d = t[y1 + x1];
  return lerp(lerp(a, b, fx), lerp(c, d, fx), fy) * (1.0f / 255.0f);
}

// Gradient (Perlin-style) noise with one of eight lattice gradients per point, quintic fade; the
// raw range of about [-0.7, 0.7] is mapped to [0, 1].
inline float gradient(float x, float y, Offset o) {
  static constexpr float kGx[8] = {1.0f, -1.0f, 0.0f, 0.0f, 0.7071f, -0.7071f, 0.7071f, -0.7071f};
  static constexpr float kGy[8] = {0.0f, 0.0f, 1.0f, -1.0f, 0.7071f, 0.7071f, -0.7071f, -0.7071f};
  x += o.x;
  y += o.y;
  const int ix = floorInt(x), iy = floorInt(y);
  const float fx = x - float(ix), fy = y - float(iy);
  const std::uint8_t* t = lattice();
  const auto dot = [&](int dx, int dy) {
    const int g = t[(((iy + dy) & 255) << 8) + ((ix + dx) & 255)] >> 5;
    return kGx[g] * (fx - float(dx)) + kGy[g] * (fy - float(dy));
  };
  const auto fade = [](float v) { return v * v * v * (v * (v * 6.0f - 15.0f) + 10.0f); };
  const float u = fade(fx), v = fade(fy);
  const float n = lerp(lerp(dot(0, 0), dot(1, 0), u), lerp(dot(0, 1), dot(1, 1), u), v);
  return clamp01(0.5f + 0.7f * n);
}

}  // namespace nbv::noise
