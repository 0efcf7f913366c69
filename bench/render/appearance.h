// How RGB images look: the light (sun direction and intensity, ambient, sky gradient), the
// per-class palette with its colour jitter and procedural textures, and the style. Style A is the
// training look, style B a different palette, texture set and light, for testing across a domain
// gap (the paper's AirSim versus Gazebo split). Everything is drawn from a seed, so the same
// (style, seed) gives the same images. Depth and labels never depend on the appearance.
//
// Colours are linear RGB in [0, 1]; the renderer lights them and encodes with gamma 2 (sqrt).
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <string>

namespace nbv {

enum class RgbStyle { kA, kB };

// "A" or "B" (case-insensitive). Throws std::invalid_argument naming the accepted values.
RgbStyle parseRgbStyle(const std::string& text);
const char* rgbStyleName(RgbStyle style);

struct Appearance {
  RgbStyle style = RgbStyle::kA;
  std::uint64_t seed = 0;
  bool shadows = true;  // cast one shadow ray per lit pixel toward the sun
  Eigen::Vector3f sun_direction{0.3f, 0.2f, 0.93f};  // unit, world frame, toward the sun
  float sun_intensity = 0.8f;
  float ambient = 0.35f;

  // Light colours: the sun's, and the sky's as seen from the ground (tints the ambient term).
  Eigen::Vector3f sun_colour{1.0f, 0.96f, 0.9f};
  Eigen::Vector3f ambient_colour{0.8f, 0.88f, 1.0f};
  // Sky gradient for rays that hit nothing: zenith, horizon, and below the horizon (haze).
  Eigen::Vector3f sky_zenith{0.12f, 0.3f, 0.7f};
  Eigen::Vector3f sky_horizon{0.62f, 0.74f, 0.9f};
  Eigen::Vector3f sky_ground{0.42f, 0.44f, 0.46f};

  // Palette: base albedo per class (by class name) and per part where a class has several looks.
  Eigen::Vector3f floor_colour{0.42f, 0.4f, 0.37f};          // "Floor": concrete
  Eigen::Vector3f water_colour{0.03f, 0.045f, 0.05f};        // the mesh named "puddles"
  Eigen::Vector3f hull_colour{0.5f, 0.07f, 0.05f};           // "Vessel" below the waterline
  Eigen::Vector3f topside_colour{0.22f, 0.23f, 0.25f};       // "Vessel" hull above the waterline
  Eigen::Vector3f deck_colour{0.2f, 0.26f, 0.2f};            // "Vessel" upward faces
  Eigen::Vector3f superstructure_colour{0.7f, 0.7f, 0.66f};  // "Vessel" above the deck
  Eigen::Vector3f rust_colour{0.3f, 0.12f, 0.04f};
  Eigen::Vector3f wall_colour{0.46f, 0.44f, 0.4f};   // "Harbor wall"
  Eigen::Vector3f quay_colour{0.38f, 0.37f, 0.35f};  // "Harbor wall" upward faces
  float unknown_saturation = 1.0f;  // "Unknown": the scene's mesh colour, scaled in saturation
  float colour_jitter = 0.08f;      // relative spread of per-object, per-tile and per-block tints

  // Textures. Scales are in metres; texture_scale multiplies all noise frequencies.
  bool gradient_noise = false;  // texture family: value noise (A) or gradient noise (B)
  float texture_scale = 1.0f;
  float tile_size = 3.0f;     // floor tiles or slabs
  float joint_width = 0.03f;  // floor joints and wall mortar
  float block_width = 1.6f;   // wall blocks (A) or panels (B)
  float block_height = 0.8f;
  bool block_bond = true;   // rows offset by half a block (masonry) or stacked (panels)
  float rust = 0.5f;        // 0..1 strength of rust streaks on the vessel
  float dirt = 0.3f;        // 0..1 strength of low-frequency stains
  float waterline = 0.55f;  // height of the red/dark paint boundary, as a fraction keel-deck

  // The look of `style` with light and colours drawn from `seed`.
  static Appearance make(RgbStyle style, std::uint64_t seed);
};

}  // namespace nbv
