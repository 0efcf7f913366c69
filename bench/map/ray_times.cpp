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
  for (int k = 0; k < 3; ++k) {
    std::size_t j = 0;
#if defined(__SSE2__)
    const __m128d inv = _mm_set1_pd(inverse), limit = _mm_set1_pd(1e9), one = _mm_set1_pd(1.0);
    const __m128d lo = _mm_set1_pd(margin), hi = _mm_set1_pd(1.0 - margin);
    const __m128d abs_mask = _mm_castsi128_pd(_mm_set1_epi64x(0x7fffffffffffffffLL));
    for (; j + 2 <= m; j += 2) {
      const __m128d f = _mm_mul_pd(inv, _mm_set_pd(double(ends[j + 1][k]), double(ends[j][k])));
      // |f| < 1e9 (false for NaN): the truncation below is then exact and in int32 range.
      const int finite = _mm_movemask_pd(_mm_cmplt_pd(_mm_and_pd(f, abs_mask), limit));
      const __m128i t = _mm_cvttpd_epi32(f);
      __m128d whole = _mm_cvtepi32_pd(t);
      const __m128d above = _mm_cmpgt_pd(whole, f);  // truncated up (negative f): floor is one less
      whole = _mm_sub_pd(whole, _mm_and_pd(above, one));
      const int down = _mm_movemask_pd(above);
      const __m128d fraction = _mm_sub_pd(f, whole);
      const int face =
          _mm_movemask_pd(_mm_or_pd(_mm_cmplt_pd(fraction, lo), _mm_cmpgt_pd(fraction, hi)));
      alignas(16) std::int32_t truncated[4];
      _mm_store_si128(reinterpret_cast<__m128i*>(truncated), t);
      for (int h = 0; h < 2; ++h) {
        const std::int32_t v = truncated[h] - ((down >> h) & 1) + KeyCoder::kMaxValue;
        key[k][j + h] = v;
        if (!((finite >> h) & 1) || v < 0 || v >= 2 * KeyCoder::kMaxValue)
          flags[j + h] |= kEndOffKeys;
        if ((face >> h) & 1) flags[j + h] |= kEndNearFace;
      }
    }
#endif
    for (; j < m; ++j) {
      const double f = inverse * double(ends[j][k]);
      if (!(std::fabs(f) < 1e9)) {
        flags[j] |= kEndOffKeys;
        key[k][j] = 0;
        continue;
      }
      const double whole = std::floor(f);
      const int v = int(whole) + KeyCoder::kMaxValue;
      key[k][j] = v;
      if (v < 0 || v >= 2 * KeyCoder::kMaxValue) flags[j] |= kEndOffKeys;
      const double fraction = f - whole;
      if (fraction < margin || fraction > 1.0 - margin) flags[j] |= kEndNearFace;
    }
  }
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
