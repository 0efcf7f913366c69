// Light: the sky gradient seen by rays that hit nothing (and mirrored by water), Lambertian sun
// plus hemispherical ambient, and the gamma-2 encoding to bytes. Inline: it runs per pixel.
#pragma once

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <cstdint>

#include "render/appearance.h"

namespace nbv {

// Sky radiance in unit direction d: horizon to zenith by elevation, a glow around the sun, and a
// haze colour below the horizon.
inline Eigen::Vector3f skyColour(const Appearance& a, const Eigen::Vector3f& d) {
  const float e = d.z();
  Eigen::Vector3f c;
  if (e >= 0.0f) {
    c = a.sky_horizon + (a.sky_zenith - a.sky_horizon) * std::sqrt(e);
  } else {
    c = a.sky_horizon + (a.sky_ground - a.sky_horizon) * std::min(1.0f, -4.0f * e);
  }
  float g = std::max(0.0f, d.dot(a.sun_direction));
  g *= g;
  g *= g;
  g *= g;  // g^8: a broad glow
  const float disc = d.dot(a.sun_direction) > 0.9995f ? 4.0f : 0.0f;
  return c + a.sun_colour * (0.35f * g * a.sun_intensity + disc);
}

// Lambertian shading of albedo under the sun (visible = not in shadow) and an ambient term that
// is stronger on upward faces, which see more sky.
inline Eigen::Vector3f shadeLambert(const Appearance& a, const Eigen::Vector3f& albedo,
                                    const Eigen::Vector3f& n, bool sunlit) {
  const float ndl = std::max(0.0f, n.dot(a.sun_direction));
  const float sky = a.ambient * (0.7f + 0.3f * n.z());
  const Eigen::Vector3f light =
      a.ambient_colour * sky + a.sun_colour * (sunlit ? a.sun_intensity * ndl : 0.0f);
  return albedo.cwiseProduct(light);
}

// Water: a dark body plus the sky mirrored with Schlick's Fresnel term and a sun glint.
inline Eigen::Vector3f shadeWater(const Appearance& a, const Eigen::Vector3f& albedo,
                                  const Eigen::Vector3f& n, const Eigen::Vector3f& view_dir,
                                  bool sunlit) {
  const float cos_i = std::min(1.0f, std::max(0.0f, -view_dir.dot(n)));
  const float m = 1.0f - cos_i, m2 = m * m;
  const float fresnel = 0.02f + 0.98f * m2 * m2 * m;
  const Eigen::Vector3f r = view_dir + 2.0f * cos_i * n;
  Eigen::Vector3f c = shadeLambert(a, albedo, n, sunlit) + skyColour(a, r) * fresnel;
  if (sunlit) {
    float s = std::max(0.0f, r.dot(a.sun_direction));
    for (int i = 0; i < 6; ++i) s *= s;  // s^64: a tight highlight
    c += a.sun_colour * (2.0f * a.sun_intensity * s);
  }
  return c;
}

// Linear [0, 1] to an 8-bit value with gamma 2 (sqrt), through a table of 8192 steps: a square
// root per channel was a visible share of an RGB pixel's cost.
inline std::uint8_t encodeGamma(float v) {
  constexpr int kSteps = 8192;
  static const auto* table = [] {
    static std::uint8_t t[kSteps + 1];
    for (int i = 0; i <= kSteps; ++i)
      t[i] = std::uint8_t(std::sqrt(float(i) / float(kSteps)) * 255.0f + 0.5f);
    return t;
  }();
  return table[int(std::clamp(v, 0.0f, 1.0f) * float(kSteps) + 0.5f)];
}

}  // namespace nbv
