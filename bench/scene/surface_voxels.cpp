// Ground-truth surface voxels. The test runs in key space (coordinates divided by the
// resolution), where voxel k is the unit box [k, k+1) on each axis: the same floor() that
// KeyCoder::key uses, so a surface point's voxel here is the voxel the map would give it.
// Boxes are half-open on their face axes (a triangle lying in the plane u = k+1 belongs to voxel
// k+1, not k), closed on the other separating axes, where only measure-zero contacts differ.
#include "scene/surface_voxels.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <array>
#include <cmath>

namespace nbv {
namespace {

using V = Eigen::Vector3d;

// Separating axis test (Akenine-Möller's 13 axes) of a triangle against the box centred at the
// origin with half size 0.5 on every axis.
bool triangleOverlapsUnitBox(const V& v0, const V& v1, const V& v2) {
  constexpr double h = 0.5;
  // Box face normals: half-open [-h, h).
  for (int a = 0; a < 3; ++a) {
    const double lo = std::min({v0[a], v1[a], v2[a]});
    const double hi = std::max({v0[a], v1[a], v2[a]});
    if (hi < -h || lo >= h) return false;
  }
  const std::array<V, 3> e = {v1 - v0, v2 - v1, v0 - v2};
  // Cross products of the box axes with the triangle edges.
  for (int a = 0; a < 3; ++a) {
    for (const V& edge : e) {
      V axis = V::Zero();
      axis[(a + 1) % 3] = -edge[(a + 2) % 3];
      axis[(a + 2) % 3] = edge[(a + 1) % 3];
      const double p0 = axis.dot(v0), p1 = axis.dot(v1), p2 = axis.dot(v2);
      const double r = h * axis.cwiseAbs().sum();
      if (std::min({p0, p1, p2}) > r || std::max({p0, p1, p2}) < -r) return false;
    }
  }
  // Triangle plane.
  const V n = e[0].cross(e[1]);
  return std::abs(n.dot(v0)) <= h * n.cwiseAbs().sum();
}

void meshVoxels(const TriangleMesh& mesh, const KeyCoder& coder, const Bounds& bounds,
                std::vector<std::uint64_t>& out) {
  const double inv = 1.0 / coder.resolution();
  // Voxel index range whose centres can lie inside the bounds (one voxel of slack each side,
  // the exact test is contains() below).
  Eigen::Vector3i clip_lo, clip_hi;
  for (int a = 0; a < 3; ++a) {
    clip_lo[a] = int(std::floor(bounds.min[a] * inv)) - 1;
    clip_hi[a] = int(std::floor(bounds.max[a] * inv)) + 1;
  }
  for (const auto& t : mesh.triangles) {
    const V u[3] = {mesh.vertices[t[0]].cast<double>() * inv,
                    mesh.vertices[t[1]].cast<double>() * inv,
                    mesh.vertices[t[2]].cast<double>() * inv};
    Eigen::Vector3i lo, hi;
    bool empty = false;
    for (int a = 0; a < 3; ++a) {
      lo[a] = std::max(clip_lo[a], int(std::floor(std::min({u[0][a], u[1][a], u[2][a]}))));
      hi[a] = std::min(clip_hi[a], int(std::floor(std::max({u[0][a], u[1][a], u[2][a]}))));
      lo[a] = std::max(lo[a], -KeyCoder::kMaxValue);
      hi[a] = std::min(hi[a], KeyCoder::kMaxValue - 1);
      empty |= lo[a] > hi[a];
    }
    if (empty) continue;
    for (int x = lo[0]; x <= hi[0]; ++x)
      for (int y = lo[1]; y <= hi[1]; ++y)
        for (int z = lo[2]; z <= hi[2]; ++z) {
          const V c(x + 0.5, y + 0.5, z + 0.5);
          if (!triangleOverlapsUnitBox(u[0] - c, u[1] - c, u[2] - c)) continue;
          VoxelKey key;
          key.k[0] = std::uint16_t(x + KeyCoder::kMaxValue);
          key.k[1] = std::uint16_t(y + KeyCoder::kMaxValue);
          key.k[2] = std::uint16_t(z + KeyCoder::kMaxValue);
          if (bounds.contains(coder.centre(key))) out.push_back(key.packed());
        }
  }
}

void sortUnique(std::vector<std::uint64_t>& v) {
  std::sort(v.begin(), v.end());
  v.erase(std::unique(v.begin(), v.end()), v.end());
}

}  // namespace

std::size_t SurfaceVoxels::total() const {
  std::size_t n = 0;
  for (const auto& c : per_class) n += c.size();
  return n;
}

SurfaceVoxels computeSurfaceVoxels(const SceneDescription& scene, const KeyCoder& coder,
                                   const Bounds& bounds) {
  std::vector<std::vector<std::uint64_t>> per_mesh(scene.meshes.size());
  tbb::parallel_for(std::size_t(0), scene.meshes.size(), [&](std::size_t m) {
    meshVoxels(scene.meshes[m], coder, bounds, per_mesh[m]);
    sortUnique(per_mesh[m]);
  });

  std::vector<std::vector<std::uint64_t>> packed(std::max(0, scene.classes.size()));
  for (std::size_t m = 0; m < scene.meshes.size(); ++m) {
    const int c = scene.meshes[m].class_id;
    if (c < 0 || c >= int(packed.size())) continue;
    packed[c].insert(packed[c].end(), per_mesh[m].begin(), per_mesh[m].end());
  }
  SurfaceVoxels out;
  out.per_class.resize(packed.size());
  for (std::size_t c = 0; c < packed.size(); ++c) {
    sortUnique(packed[c]);
    out.per_class[c].reserve(packed[c].size());
    for (std::uint64_t p : packed[c]) {
      VoxelKey key;
      key.k[0] = std::uint16_t(p >> 32);
      key.k[1] = std::uint16_t(p >> 16);
      key.k[2] = std::uint16_t(p);
      out.per_class[c].push_back(key);
    }
  }
  return out;
}

}  // namespace nbv
