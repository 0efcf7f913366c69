// Meshes for tests that build scenes in code: a quad and an axis-aligned box, wound outward.
#pragma once

#include <Eigen/Core>
#include <string>

#include "scene/scene.h"

namespace nbv::test {

// Two triangles a b c and a c d.
inline TriangleMesh quadMesh(const Eigen::Vector3f& a, const Eigen::Vector3f& b,
                             const Eigen::Vector3f& c, const Eigen::Vector3f& d, int class_id,
                             const std::string& name = "") {
  TriangleMesh m;
  m.name = name;
  m.class_id = class_id;
  m.vertices = {a, b, c, d};
  m.triangles = {{0, 1, 2}, {0, 2, 3}};
  return m;
}

// The closed box lo .. hi, 12 triangles with outward normals.
inline TriangleMesh boxMesh(const Eigen::Vector3f& lo, const Eigen::Vector3f& hi, int class_id,
                            const std::string& name = "") {
  TriangleMesh m;
  m.name = name;
  m.class_id = class_id;
  for (int i = 0; i < 8; ++i)
    m.vertices.emplace_back(i & 1 ? hi.x() : lo.x(), i & 2 ? hi.y() : lo.y(),
                            i & 4 ? hi.z() : lo.z());
  m.triangles = {{0, 2, 3}, {0, 3, 1}, {4, 5, 7}, {4, 7, 6}, {0, 1, 5}, {0, 5, 4},
                 {2, 6, 7}, {2, 7, 3}, {0, 4, 6}, {0, 6, 2}, {1, 3, 7}, {1, 7, 5}};
  return m;
}

}  // namespace nbv::test
