// Surface looks per mesh: which procedural texture a mesh gets (chosen by its class name, and by
// object name for water and containers), and the albedo of a world point on it. Texture
// coordinates come from the world point projected along the dominant normal axis, so meshes need
// no UVs.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <vector>

#include "render/appearance.h"
#include "render/noise.h"
#include "scene/scene.h"

namespace nbv {

enum class Surface : std::uint8_t {
  kPlain,      // a class the palette does not know: the scene's colour with mottling
  kFloor,      // "Floor": concrete tiles or slabs
  kWater,      // an object named "puddle..." or "water...": dark, reflects the sky
  kVessel,     // "Vessel": red/dark hull split at the waterline, deck, superstructure, rust
  kWall,       // "Harbor wall": blocks or panels, paved top
  kObject,     // "Unknown": the scene's per-object colour, painted metal with rust spots
  kContainer,  // "Unknown" objects named "container...": corrugated sides
};

// What a mesh's geometry says about its look; independent of the appearance, computed once.
struct MeshShape {
  Surface surface = Surface::kPlain;
  float z_min = 0.0f;
  float z_deck = 0.0f;  // kVessel: the height of the largest upward-facing area (the main deck)
};

std::vector<MeshShape> meshShapes(const SceneDescription& scene);

// A mesh's look under one appearance.
struct MeshLook {
  Surface surface = Surface::kPlain;
  Eigen::Vector3f base{0.5f, 0.5f, 0.5f};
  std::uint32_t seed = 0;  // hash seed (tiles, blocks), distinct per mesh and appearance seed
  noise::Offset layer[3];  // noise layers: fine speckle or mottling, stains or streaks, spots
  float z_min = 0.0f;
  float waterline = 0.0f;
  float z_deck = 0.0f;
};

std::vector<MeshLook> meshLooks(const SceneDescription& scene, const std::vector<MeshShape>& shapes,
                                const Appearance& look);

// Albedo (linear RGB) at world point p with unit normal n facing the viewer.
Eigen::Vector3f albedo(const Appearance& a, const MeshLook& m, const Eigen::Vector3f& p,
                       const Eigen::Vector3f& n);

}  // namespace nbv
