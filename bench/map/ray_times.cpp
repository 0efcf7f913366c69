#include "map/ray_times.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

#include <algorithm>
#include <cmath>

namespace nbv {

void endKeys(const Eigen::Vector3f* ends, std::size_t m, double inverse, double margin,
             std::int32_t (&key)[3][kRayChunk], std::uint8_t* flags) {
  std::fill(flags, flags + m, std::uint8_t(0));
  // The definition (KeyCoder::key's double arithmetic), for one coordinate.
  auto exact = [&](std::size_t j, int k) {
    const double f = inverse * double(ends[j][k]);
    if (!(std::fabs(f) < 1e9)) {
      flags[j] |= kEndOffKeys;
      key[k][j] = 0;
      return;
    }
    const double whole = std::floor(f);
    const int v = int(whole) + KeyCoder::kMaxValue;
    key[k][j] = v;
    if (v < 0 || v >= 2 * KeyCoder::kMaxValue) flags[j] |= kEndOffKeys;
    const double fraction = f - whole;
    if (fraction < margin || fraction > 1.0 - margin) flags[j] |= kEndNearFace;
  };
  std::size_t vectorised = 0;
#if defined(__SSE2__)
  // Four at a time in float, exact where it is safe: the float product y = float(inverse) * x
  // differs from the double one by at most |y| 2^-23 (two roundings), so by 0.005 for |y| <
  // kFloatSpan and by 2.5e-4 for |y| < kNearSpan (82 m at 0.04 m voxels). When y is at least
  // kBand (kNearBand for |y| < kNearSpan, where `margin` leaves room) from an integer, both have
  // the same floor and the point lies farther than `margin` from a face on that axis.
  // Coordinates nearer an integer, larger, or not finite take the definition.
  constexpr float kBand = 0.01f, kFloatSpan = 40000.0f;
  constexpr float kNearBand = 0.001f, kNearSpan = 2048.0f;
  if (margin < double(kBand)) {
    const bool near_band = margin <= 0.0005;  // kNearBand - 2.5e-4 - margin >= 2.5e-4
    vectorised = m & ~std::size_t(3);
    float coordinate[3][kRayChunk];
    for (std::size_t j = 0; j < vectorised; ++j)
      for (int k = 0; k < 3; ++k) coordinate[k][j] = ends[j][k];
    const __m128 inv = _mm_set1_ps(float(inverse)), one = _mm_set1_ps(1.0f);
    const __m128 band_lo = _mm_set1_ps(kBand), band_hi = _mm_set1_ps(1.0f - kBand);
    const __m128 near_lo = _mm_set1_ps(kNearBand), near_hi = _mm_set1_ps(1.0f - kNearBand);
    const __m128 span = _mm_set1_ps(kFloatSpan);
    const __m128 near_span = _mm_set1_ps(near_band ? kNearSpan : 0.0f);
    const __m128 abs_mask = _mm_castsi128_ps(_mm_set1_epi32(0x7fffffff));
    const __m128i offset = _mm_set1_epi32(KeyCoder::kMaxValue);
    const __m128i below = _mm_set1_epi32(-1), top = _mm_set1_epi32(2 * KeyCoder::kMaxValue);
    for (int k = 0; k < 3; ++k)
      for (std::size_t j = 0; j < vectorised; j += 4) {
        const __m128 y = _mm_mul_ps(inv, _mm_loadu_ps(&coordinate[k][j]));
        const __m128 magnitude = _mm_and_ps(y, abs_mask);
        const __m128 small = _mm_cmplt_ps(magnitude, span);  // false for NaN
        const __m128 near = _mm_cmplt_ps(magnitude, near_span);
        const __m128 lo = _mm_or_ps(_mm_and_ps(near, near_lo), _mm_andnot_ps(near, band_lo));
        const __m128 hi = _mm_or_ps(_mm_and_ps(near, near_hi), _mm_andnot_ps(near, band_hi));
        const __m128i t = _mm_cvttps_epi32(y);
        const __m128 truncated = _mm_cvtepi32_ps(t);
        const __m128 above = _mm_cmpgt_ps(truncated, y);  // truncated up: floor is one less
        const __m128 fraction = _mm_sub_ps(y, _mm_sub_ps(truncated, _mm_and_ps(above, one)));
        const __m128 safe = _mm_and_ps(
            small, _mm_and_ps(_mm_cmpge_ps(fraction, lo), _mm_cmple_ps(fraction, hi)));
        const __m128i v = _mm_add_epi32(_mm_add_epi32(t, _mm_castps_si128(above)), offset);
        _mm_storeu_si128(reinterpret_cast<__m128i*>(&key[k][j]), v);
        const int on_keys = _mm_movemask_ps(
            _mm_castsi128_ps(_mm_and_si128(_mm_cmpgt_epi32(v, below), _mm_cmplt_epi32(v, top))));
        const int safe_lanes = _mm_movemask_ps(safe);
        if ((safe_lanes & on_keys) == 0xF) continue;  // the usual case: all four done
        for (int h = 0; h < 4; ++h) {
          if (!((safe_lanes >> h) & 1))
            exact(j + std::size_t(h), k);
          else if (!((on_keys >> h) & 1))
            flags[j + std::size_t(h)] |= kEndOffKeys;
        }
      }
  }
#endif
  for (int k = 0; k < 3; ++k)
    for (std::size_t j = vectorised; j < m; ++j) exact(j, k);
}

void inRangeChunk(const Eigen::Vector3f* ends, std::size_t m, const Eigen::Vector3f& origin,
                  double max_range, std::uint8_t* in) {
  if (max_range < 0.0) {
    std::fill(in, in + m, std::uint8_t(1));
    return;
  }
  std::size_t j = 0;
#if defined(__SSE2__)
  // Float bounds strictly inside the band (1 -+ 1e-6) max_range^2: below the first the root is
  // surely at most max_range, above the second surely more.
  const double square = max_range * max_range;
  const float sure_in = std::nextafter(float(square * (1.0 - 1e-6)), 0.0f);
  const float sure_out = std::nextafter(float(square * (1.0 + 1e-6)), HUGE_VALF);
  const __m128 below = _mm_set1_ps(sure_in), above = _mm_set1_ps(sure_out);
  const __m128 ox = _mm_set1_ps(origin[0]), oy = _mm_set1_ps(origin[1]), oz = _mm_set1_ps(origin[2]);
  for (; j + 4 <= m; j += 4) {
    const Eigen::Vector3f* p = ends + j;
    const __m128 dx = _mm_sub_ps(_mm_set_ps(p[3][0], p[2][0], p[1][0], p[0][0]), ox);
    const __m128 dy = _mm_sub_ps(_mm_set_ps(p[3][1], p[2][1], p[1][1], p[0][1]), oy);
    const __m128 dz = _mm_sub_ps(_mm_set_ps(p[3][2], p[2][2], p[1][2], p[0][2]), oz);
    // (dx dx + dy dy) + dz dz, in inRange's order.
    const __m128 norm2 =
        _mm_add_ps(_mm_add_ps(_mm_mul_ps(dx, dx), _mm_mul_ps(dy, dy)), _mm_mul_ps(dz, dz));
    const int sure = _mm_movemask_ps(_mm_cmplt_ps(norm2, below));
    const int out = _mm_movemask_ps(_mm_cmpgt_ps(norm2, above));  // false for NaN
    for (int h = 0; h < 4; ++h)
      in[j + std::size_t(h)] = (sure >> h) & 1 ? 1
                               : (out >> h) & 1 ? 0
                                                : std::uint8_t(inRange(p[h], origin, max_range));
  }
#endif
  for (; j < m; ++j) in[j] = inRange(ends[j], origin, max_range);
}

bool prepareRays(const KeyCoder& coder, const Eigen::Vector3f& origin,
                 std::span<const Eigen::Vector3f> ends, PreparedRays& rays, bool times,
                 RayChunkVisitor* visitor) {
  VoxelKey origin_key;
  if (!coder.key(origin.cast<double>(), origin_key)) return false;
  rays.origin_key = origin_key;
  const std::size_t n = ends.size();
  rays.times.resize(times ? n : 0);
  rays.direction.resize(n);
  rays.length.resize(n);
  rays.end_key.resize(n);
  rays.kind.resize(n);
  rays.octant.resize(n);
  const double inverse = 1.0 / coder.resolution();
  const double margin = kFaceMargin * inverse;
  double* border_lo = rays.border_lo;
  double* border_hi = rays.border_hi;
  for (int k = 0; k < 3; ++k) {
    const double centre = coder.centre(origin_key.k[k]);
    border_lo[k] = centre + double(float(-1 * coder.resolution() * 0.5));
    border_hi[k] = centre + double(float(1 * coder.resolution() * 0.5));
  }
  const double resolution = coder.resolution();
  tbb::parallel_for(
      tbb::blocked_range<std::size_t>(0, n, 4096),
      [&](const tbb::blocked_range<std::size_t>& range) {
        constexpr std::size_t kChunk = kRayChunk;
        float dir[3][kChunk], length[kChunk];
        double t0[3][kChunk], td[3][kChunk];
        for (std::size_t c0 = range.begin(); c0 < range.end(); c0 += kChunk) {
          const std::size_t m = std::min(kChunk, range.end() - c0);
          for (std::size_t j = 0; j < m; ++j)
            for (int k = 0; k < 3; ++k) dir[k][j] = ends[c0 + j][k] - origin[k];
          std::size_t j = 0;
#if defined(__SSE2__)
          // The same IEEE operations four (float) or two (double) at a time: bit for bit rayStart.
          const __m128d res2 = _mm_set1_pd(resolution);
          const __m128d abs_mask = _mm_castsi128_pd(_mm_set1_epi64x(0x7fffffffffffffffLL));
          for (; j + 4 <= m; j += 4) {
            const __m128 x = _mm_loadu_ps(&dir[0][j]), y = _mm_loadu_ps(&dir[1][j]),
                         z = _mm_loadu_ps(&dir[2][j]);
            const __m128 len = _mm_sqrt_ps(
                _mm_add_ps(_mm_add_ps(_mm_mul_ps(x, x), _mm_mul_ps(y, y)), _mm_mul_ps(z, z)));
            _mm_storeu_ps(&length[j], len);
            for (int k = 0; k < 3; ++k) {
              const __m128 d = _mm_div_ps(_mm_loadu_ps(&dir[k][j]), len);
              _mm_storeu_ps(&dir[k][j], d);
              if (!times) continue;
              const __m128d lo = _mm_set1_pd(border_lo[k] - double(origin[k]));
              const __m128d hi = _mm_set1_pd(border_hi[k] - double(origin[k]));
              for (int half = 0; half < 2; ++half) {
                const __m128d dd = _mm_cvtps_pd(half ? _mm_movehl_ps(d, d) : d);
                const __m128d positive = _mm_cmpgt_pd(dd, _mm_setzero_pd());
                const __m128d b = _mm_or_pd(_mm_and_pd(positive, hi), _mm_andnot_pd(positive, lo));
                _mm_storeu_pd(&t0[k][j + 2 * half], _mm_div_pd(b, dd));
                _mm_storeu_pd(&td[k][j + 2 * half], _mm_div_pd(res2, _mm_and_pd(dd, abs_mask)));
              }
            }
          }
#endif
          for (; j < m; ++j) {
            length[j] = float(std::sqrt(
                double(dir[0][j] * dir[0][j] + dir[1][j] * dir[1][j] + dir[2][j] * dir[2][j])));
            for (int k = 0; k < 3; ++k) {
              const float d = dir[k][j] / length[j];
              dir[k][j] = d;
              if (!times) continue;
              t0[k][j] = ((d > 0.0f ? border_hi[k] : border_lo[k]) - double(origin[k])) / double(d);
              td[k][j] = resolution / double(std::fabs(d));
            }
          }
          // End keys (KeyCoder::key's floor(inverse * coordinate)) and the end point's place in
          // its voxel, two rays at a time in SSE2; bit for bit the scalar arithmetic.
          std::int32_t key[3][kChunk];
          std::uint8_t flags[kChunk];  // kEndOffKeys, kEndNearFace
          endKeys(ends.data() + c0, m, inverse, margin, key, flags);
          for (std::size_t j = 0; j < m; ++j) {
            const std::size_t i = c0 + j;
            std::uint8_t& kind = rays.kind[i];
            bool fragile = flags[j] & kEndOffKeys, same = true;
            for (int k = 0; k < 3; ++k) {
              rays.end_key[i].k[k] = std::uint16_t(key[k][j]);
              same = same && key[k][j] == int(origin_key.k[k]);
              fragile = fragile || dir[k][j] == 0.0f;
            }
            const bool near_face = flags[j] & kEndNearFace;
            if (fragile) {
              kind = PreparedRays::kFragile;  // forEachRayKey decides
              continue;
            }
            if (same && !near_face) {
              kind = PreparedRays::kInOrigin;
              continue;
            }
            kind = near_face ? PreparedRays::kNearFace : PreparedRays::kTraced;
            int octant = 0;
            for (int k = 0; k < 3; ++k) {
              rays.direction[i][k] = dir[k][j];
              octant |= (dir[k][j] > 0.0f ? 1 : 0) << k;
            }
            rays.length[i] = length[j];
            rays.octant[i] = std::uint8_t(octant);
            if (!times || near_face) continue;
            RayTimes& r = rays.times[i];
            for (int k = 0; k < 3; ++k) {
              r.t0[k] = t0[k][j];
              r.td[k] = td[k][j];
            }
            r.length = double(length[j]);
          }
          if (visitor) visitor->chunk(c0, m, dir);
        }
      });
  return true;
}

}  // namespace nbv
