// Procedural textures. Each costs a handful of hashed-noise lookups per pixel: this runs once per
// RGB pixel, inside the render budget (RGB with shadows at 3x a single-thread rtcIntersect1 loop).
#include "render/materials.h"

#include <nbv/services.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <map>
#include <string>

#include "render/noise.h"

namespace nbv {
namespace {

using V3 = Eigen::Vector3f;
using noise::hash;
using noise::smoothstep;
using noise::unit;

std::string lower(const std::string& s) {
  std::string out;
  for (unsigned char c : s) out += char(std::tolower(c));
  return out;
}

Surface surfaceOf(const SceneDescription& scene, const TriangleMesh& m) {
  const std::string object = lower(m.name.substr(0, m.name.find('/')));
  const std::string cls =
      m.class_id >= 0 && m.class_id < scene.classes.size() ? scene.classes.names[m.class_id] : "";
  if (object.rfind("puddle", 0) == 0 || object.rfind("water", 0) == 0) return Surface::kWater;
  if (cls == "Floor") return Surface::kFloor;
  if (cls == "Vessel") return Surface::kVessel;
  if (cls == "Harbor wall") return Surface::kWall;
  if (cls == "Unknown")
    return object.find("container") != std::string::npos ? Surface::kContainer : Surface::kObject;
  return Surface::kPlain;
}

// The main deck: the height holding the most upward-facing area, in 0.25 m bins.
float deckHeight(const TriangleMesh& m, float z_max) {
  std::map<int, float> area_at;
  for (const Eigen::Vector3i& t : m.triangles) {
    const V3 a = m.vertices[t[0]], b = m.vertices[t[1]], c = m.vertices[t[2]];
    const V3 cross = (b - a).cross(c - a);
    const float area2 = cross.norm();
    if (area2 <= 0.0f || std::abs(cross.z()) < 0.95f * area2) continue;
    area_at[int(std::floor((a.z() + b.z() + c.z()) / 3.0f / 0.25f))] += area2;
  }
  if (area_at.empty()) return z_max;
  const auto best =
      std::max_element(area_at.begin(), area_at.end(),
                       [](const auto& l, const auto& r) { return l.second < r.second; });
  return (float(best->first) + 0.5f) * 0.25f;
}

// The texture family as a template argument, so the noise inlines into each texture.
template <bool G>
float basis(float x, float y, noise::Offset o) {
  return G ? noise::gradient(x, y, o) : noise::value(x, y, o);
}

float tint(std::uint32_t h, float jitter) { return 1.0f + jitter * (2.0f * unit(h) - 1.0f); }

// Distance to the nearest cell edge, in cell units, of the fractional part f.
float edge(float f) { return std::min(f, 1.0f - f); }

float fract(float x) { return x - float(noise::floorInt(x)); }

V3 saturate(const V3& c, float s) {
  const float grey = (c.x() + c.y() + c.z()) / 3.0f;
  return (V3::Constant(grey) + (c - V3::Constant(grey)) * s).cwiseMax(0.0f).cwiseMin(1.0f);
}

// Concrete tiles (A) or slabs (B) with joints, per-tile tint, speckle and large stains.
template <bool G>
V3 concrete(const Appearance& a, const V3& colour, float tile, float u, float v, std::uint32_t seed,
            noise::Offset speck_at, noise::Offset stain_at) {
  const float ts = a.texture_scale;
  const float inv_tile = 1.0f / tile;
  const float tu = u * inv_tile, tv = v * inv_tile;
  const int iu = noise::floorInt(tu), iv = noise::floorInt(tv);
  const float joint_dist = std::min(edge(tu - float(iu)), edge(tv - float(iv))) * tile;
  const float joint = joint_dist < a.joint_width ? 0.62f : 1.0f;
  const float t = tint(hash(iu, iv, seed), a.colour_jitter);
  const float speck = 0.82f + 0.36f * basis<G>(2.7f * ts * u, 2.7f * ts * v, speck_at);
  const float stain = basis<G>(0.09f * ts * u, 0.09f * ts * v, stain_at);
  const float dirt = 1.0f - 0.55f * a.dirt * smoothstep(0.45f, 0.85f, stain);
  return colour * (t * speck * dirt * joint);
}

template <bool G>
V3 wall(const Appearance& a, const MeshLook& m, const V3& p, bool up, float h) {
  if (up)
    return concrete<G>(a, a.quay_colour, 0.6f * a.tile_size, p.x(), p.y(), m.seed + 21, m.layer[2],
                       m.layer[1]);
  const float ts = a.texture_scale;
  const float v = p.z() * (1.0f / a.block_height);
  const int row = noise::floorInt(v);
  const float offset = a.block_bond && (row & 1) ? 0.5f : 0.0f;
  const float u = h * (1.0f / a.block_width) + offset;
  const int col = noise::floorInt(u);
  const float mortar_dist =
      std::min(edge(u - float(col)) * a.block_width, edge(v - float(row)) * a.block_height);
  const float mortar = mortar_dist < a.joint_width ? 0.55f : 1.0f;
  const float t = tint(hash(col, row, m.seed), 1.5f * a.colour_jitter);
  const float speck = 0.8f + 0.4f * basis<G>(3.1f * ts * h, 3.1f * ts * p.z(), m.layer[0]);
  // Water stains run down the wall: noise stretched vertically.
  const float streak = basis<G>(1.3f * ts * h, 0.11f * ts * p.z(), m.layer[1]);
  const float stain = 1.0f - 0.5f * a.dirt * smoothstep(0.5f, 0.85f, streak);
  // Damp, darker foot of the wall.
  const float damp = 0.7f + 0.3f * smoothstep(0.0f, 1.2f, p.z() - m.z_min);
  return a.wall_colour * (t * speck * stain * damp * mortar);
}

template <bool G>
V3 vessel(const Appearance& a, const MeshLook& m, const V3& p, bool up, float h) {
  const float ts = a.texture_scale;
  const float z = p.z();
  const float mottle = 0.86f + 0.28f * basis<G>(0.8f * ts * h, 0.8f * ts * z, m.layer[0]);
  if (up && z > m.waterline) {
    const float plates =
        std::min(edge(fract(p.x() * (1.0f / 1.5f))), edge(fract(p.y() * (1.0f / 1.5f)))) < 0.015f
            ? 0.82f
            : 1.0f;
    return a.deck_colour * (mottle * plates);
  }
  if (!up && z > m.z_deck + 0.5f) {
    // Superstructure: light paint with rows of dark windows.
    const float fz = fract(z * (1.0f / 2.6f)), fh = fract(h * (1.0f / 1.8f));
    const bool window = fz > 0.5f && fz < 0.72f && fh > 0.25f && fh < 0.7f;
    return window ? V3(0.03f, 0.035f, 0.04f) : V3(a.superstructure_colour * mottle);
  }
  // Hull: antifouling red below the waterline, a black boot-top band, dark topsides above.
  if (std::abs(z - m.waterline) < 0.22f) return V3(0.025f, 0.025f, 0.028f) * mottle;
  V3 c = (z < m.waterline ? a.hull_colour : a.topside_colour) * mottle;
  const float seam_dist =
      std::min(edge(fract(z * (1.0f / 2.2f))) * 2.2f, edge(fract(h * (1.0f / 7.5f))) * 7.5f);
  if (seam_dist < 0.025f) c *= 0.78f;
  // Rust streaks: noise stretched along z, stronger toward the deck edge where water runs off.
  const float s = basis<G>(2.2f * ts * h, 0.16f * ts * z, m.layer[1]);
  const float reach = 0.55f + 0.45f * smoothstep(m.waterline, m.z_deck, z);
  const float r = a.rust * reach * smoothstep(0.58f, 0.86f, s);
  return c + (a.rust_colour - c) * r;
}

template <bool G>
V3 object(const Appearance& a, const MeshLook& m, bool up, float h, float u, float v) {
  const float ts = a.texture_scale;
  V3 c = m.base * (0.85f + 0.3f * basis<G>(1.1f * ts * u, 1.1f * ts * v, m.layer[0]));
  if (m.surface == Surface::kContainer && !up)
    c *= 0.84f + 0.16f * std::abs(2.0f * fract(h * (1.0f / 0.3f)) - 1.0f);
  const float spots = basis<G>(0.9f * ts * u, 0.9f * ts * v, m.layer[2]);
  const float r = 0.6f * a.rust * smoothstep(0.68f, 0.9f, spots);
  return c + (a.rust_colour - c) * r;
}

}  // namespace

std::vector<MeshShape> meshShapes(const SceneDescription& scene) {
  std::vector<MeshShape> shapes;
  shapes.reserve(scene.meshes.size());
  for (const TriangleMesh& m : scene.meshes) {
    MeshShape s;
    s.surface = surfaceOf(scene, m);
    float z_min = 0.0f, z_max = 0.0f;
    if (!m.vertices.empty()) {
      z_min = z_max = m.vertices.front().z();
      for (const V3& v : m.vertices) {
        z_min = std::min(z_min, v.z());
        z_max = std::max(z_max, v.z());
      }
    }
    s.z_min = z_min;
    s.z_deck = s.surface == Surface::kVessel ? deckHeight(m, z_max) : z_max;
    shapes.push_back(s);
  }
  return shapes;
}

std::vector<MeshLook> meshLooks(const SceneDescription& scene, const std::vector<MeshShape>& shapes,
                                const Appearance& look) {
  std::vector<MeshLook> looks(shapes.size());
  for (std::size_t i = 0; i < shapes.size(); ++i) {
    MeshLook& l = looks[i];
    const MeshShape& s = shapes[i];
    const TriangleMesh& mesh = scene.meshes[i];
    l.surface = s.surface;
    std::uint64_t x = look.seed ^ (0x9E3779B97F4A7C15ull * (i + 1));
    const std::uint64_t h = Rng::splitmix(x);
    l.seed = std::uint32_t(h) ^ std::uint32_t(h >> 32);
    for (int k = 0; k < 3; ++k) l.layer[k] = noise::offsetOf(l.seed + 0x9e3779b9u * (k + 1));
    l.z_min = s.z_min;
    l.z_deck = s.z_deck;
    l.waterline = s.z_min + look.waterline * (s.z_deck - s.z_min);
    // Per-object variety from the scene's colour (crane, containers, clutter), jittered per seed.
    const float g = tint(std::uint32_t(h >> 7), 2.0f * look.colour_jitter);
    switch (s.surface) {
      case Surface::kObject:
      case Surface::kContainer:
        l.base = (saturate(mesh.colour, look.unknown_saturation) * g).cwiseMin(1.0f);
        break;
      case Surface::kPlain: {
        const int c = mesh.class_id;
        const V3 base =
            c >= 0 && c < int(scene.class_colours.size()) ? scene.class_colours[c] : mesh.colour;
        l.base = (base * g).cwiseMin(1.0f);
        break;
      }
      default:
        l.base = V3::Constant(g);
    }
  }
  return looks;
}

namespace {

template <bool G>
V3 albedoOf(const Appearance& a, const MeshLook& m, const V3& p, const V3& n) {
  const float ax = std::abs(n.x()), ay = std::abs(n.y()), az = std::abs(n.z());
  const bool up = az >= ax && az >= ay;
  // Texture coordinates: the plane across the dominant normal axis; h runs along a vertical face.
  const float h = ax > ay ? p.y() : p.x();
  const float u = up ? p.x() : h, v = up ? p.y() : p.z();
  switch (m.surface) {
    case Surface::kFloor:
      return concrete<G>(a, a.floor_colour, a.tile_size, u, v, m.seed, m.layer[0], m.layer[1]) *
             m.base.x();
    case Surface::kWater:
      return a.water_colour;
    case Surface::kVessel:
      return vessel<G>(a, m, p, up, h);
    case Surface::kWall:
      return wall<G>(a, m, p, up, h);
    case Surface::kObject:
    case Surface::kContainer:
    case Surface::kPlain:
      return object<G>(a, m, up, h, u, v);
  }
  return m.base;
}

}  // namespace

Eigen::Vector3f albedo(const Appearance& a, const MeshLook& m, const Eigen::Vector3f& p,
                       const Eigen::Vector3f& n) {
  return a.gradient_noise ? albedoOf<true>(a, m, p, n) : albedoOf<false>(a, m, p, n);
}

}  // namespace nbv
