// The two looks. Style A: clear midday-to-afternoon light, blue sky, light concrete tiles,
// masonry blocks, a red hull with dark grey topsides. Style B: lower, warmer sun or hazy light,
// a paler sky, darker and larger concrete slabs, stacked formwork panels, a maroon hull with
// navy topsides, and gradient instead of value noise. The classes keep their shapes and their
// places in the dock, so a segmenter trained on A with colour augmentation still has what it
// needs on B.
#include "render/appearance.h"

#include <nbv/services.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <stdexcept>

namespace nbv {
namespace {

using V3 = Eigen::Vector3f;

float draw(Rng& rng, double lo, double hi) { return float(rng.uniform(lo, hi)); }

// A colour with its brightness scaled by up to +-`spread` and each channel by up to +-spread/2.
V3 jitter(Rng& rng, const V3& c, float spread) {
  const float gain = 1.0f + draw(rng, -spread, spread);
  V3 out;
  for (int i = 0; i < 3; ++i)
    out[i] = std::clamp(c[i] * gain * (1.0f + draw(rng, -0.5 * spread, 0.5 * spread)), 0.0f, 1.0f);
  return out;
}

V3 mix(const V3& a, const V3& b, float t) { return a + (b - a) * t; }

}  // namespace

RgbStyle parseRgbStyle(const std::string& text) {
  std::string t;
  for (unsigned char c : text) t += char(std::toupper(c));
  if (t == "A") return RgbStyle::kA;
  if (t == "B") return RgbStyle::kB;
  throw std::invalid_argument("unknown RGB style '" + text + "'; expected A or B");
}

const char* rgbStyleName(RgbStyle style) { return style == RgbStyle::kA ? "A" : "B"; }

Appearance Appearance::make(RgbStyle style, std::uint64_t seed) {
  Appearance a;
  a.style = style;
  a.seed = seed;
  Rng rng(deriveSeed(seed, style == RgbStyle::kA ? "appearance/A" : "appearance/B"));
  const bool b = style == RgbStyle::kB;

  // The sun: any azimuth; elevation like the hours of the day each style covers.
  const float azimuth = draw(rng, 0.0, 2.0 * M_PI);
  const float elevation = float(M_PI / 180.0) * (b ? draw(rng, 10.0, 42.0) : draw(rng, 28.0, 72.0));
  a.sun_direction = V3(std::cos(elevation) * std::cos(azimuth),
                       std::cos(elevation) * std::sin(azimuth), std::sin(elevation));
  // Low sun is redder: mix toward orange by how close it is to the horizon.
  const float low = std::clamp(1.0f - elevation / float(M_PI / 180.0 * 45.0), 0.0f, 1.0f);
  const V3 white = b ? V3(1.0f, 0.93f, 0.84f) : V3(1.0f, 0.97f, 0.92f);
  a.sun_colour = mix(white, V3(1.0f, 0.7f, 0.45f), (b ? 0.8f : 0.5f) * low);
  a.sun_intensity = b ? draw(rng, 0.7, 1.05) : draw(rng, 0.95, 1.35);
  a.ambient = b ? draw(rng, 0.3, 0.45) : draw(rng, 0.2, 0.32);

  if (!b) {
    a.sky_zenith = jitter(rng, V3(0.1f, 0.26f, 0.68f), 0.12f);
    a.sky_horizon = jitter(rng, V3(0.6f, 0.72f, 0.9f), 0.06f);
    a.sky_ground = V3(0.45f, 0.47f, 0.5f);
    a.ambient_colour = V3(0.78f, 0.86f, 1.0f);
  } else {
    a.sky_zenith = jitter(rng, V3(0.34f, 0.42f, 0.56f), 0.1f);
    a.sky_horizon = jitter(rng, mix(V3(0.8f, 0.8f, 0.78f), V3(0.92f, 0.74f, 0.58f), low), 0.06f);
    a.sky_ground = V3(0.5f, 0.48f, 0.45f);
    a.ambient_colour = V3(0.92f, 0.9f, 0.88f);
  }

  const float j = b ? 0.12f : 0.1f;
  a.colour_jitter = b ? 0.1f : 0.08f;
  if (!b) {
    a.floor_colour = jitter(rng, V3(0.45f, 0.43f, 0.4f), j);
    a.water_colour = V3(0.025f, 0.04f, 0.045f);
    a.hull_colour = jitter(rng, V3(0.5f, 0.06f, 0.04f), j);
    a.topside_colour = jitter(rng, V3(0.2f, 0.21f, 0.23f), j);
    a.deck_colour = jitter(rng, V3(0.2f, 0.27f, 0.21f), j);
    a.superstructure_colour = jitter(rng, V3(0.72f, 0.72f, 0.68f), 0.5f * j);
    a.rust_colour = jitter(rng, V3(0.3f, 0.12f, 0.04f), j);
    a.wall_colour = jitter(rng, V3(0.5f, 0.47f, 0.42f), j);
    a.quay_colour = jitter(rng, V3(0.4f, 0.39f, 0.37f), j);
    a.unknown_saturation = 1.0f;
  } else {
    a.floor_colour = jitter(rng, V3(0.3f, 0.29f, 0.28f), j);
    a.water_colour = V3(0.04f, 0.045f, 0.04f);
    a.hull_colour = jitter(rng, V3(0.34f, 0.07f, 0.07f), j);
    a.topside_colour = jitter(rng, V3(0.07f, 0.1f, 0.16f), j);
    a.deck_colour = jitter(rng, V3(0.22f, 0.12f, 0.09f), j);
    a.superstructure_colour = jitter(rng, V3(0.62f, 0.6f, 0.52f), 0.5f * j);
    a.rust_colour = jitter(rng, V3(0.22f, 0.1f, 0.05f), j);
    a.wall_colour = jitter(rng, V3(0.36f, 0.38f, 0.4f), j);
    a.quay_colour = jitter(rng, V3(0.33f, 0.32f, 0.3f), j);
    a.unknown_saturation = 0.7f;
  }

  a.gradient_noise = b;
  a.texture_scale = b ? draw(rng, 0.6, 1.1) : draw(rng, 0.8, 1.4);
  a.tile_size = b ? draw(rng, 5.0, 8.0) : draw(rng, 2.0, 4.0);
  a.joint_width = b ? 0.06f : 0.03f;
  a.block_width = b ? draw(rng, 3.0, 4.5) : draw(rng, 1.2, 2.0);
  a.block_height = b ? draw(rng, 1.8, 2.6) : draw(rng, 0.5, 0.9);
  a.block_bond = !b;
  a.rust = b ? draw(rng, 0.5, 1.0) : draw(rng, 0.2, 0.7);
  a.dirt = b ? draw(rng, 0.3, 0.6) : draw(rng, 0.15, 0.4);
  a.waterline = draw(rng, 0.45, 0.65);
  return a;
}

}  // namespace nbv
