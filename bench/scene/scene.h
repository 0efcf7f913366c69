// The scene: meshes with a class each, the workspace and the start pose, read from a YAML file.
#pragma once

#include <Eigen/Core>
#include <stdexcept>
#include <string>
#include <vector>

#include <nbv/types.h>

namespace nbv {

class SceneError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct TriangleMesh {
  std::string name;  // object name (from the YAML or the mesh file's node)
  int class_id = 0;
  std::vector<Eigen::Vector3f> vertices;     // world frame, metres, z up
  std::vector<Eigen::Vector3i> triangles;    // indices into vertices
  Eigen::Vector3f colour{0.5f, 0.5f, 0.5f};  // linear RGB in [0, 1]
};

struct SceneDescription {
  std::string path;  // the YAML file
  std::string name;
  ClassSet classes;
  std::vector<Eigen::Vector3f> class_colours;  // one per class, for label palettes and flat RGB
  std::vector<TriangleMesh> meshes;
  Bounds workspace;   // where the UAV may fly and where the map is assessed
  Bounds assessment;  // where ground-truth surface (coverage) is counted; default: the workspace.
                      // Larger than the workspace when surfaces such as the floor and the walls
                      // lie outside the flying volume.
  Pose start;
  std::string hash;  // hex digest of the YAML and every mesh file it names

  std::size_t triangleCount() const;
};

// Reads a scene YAML. Throws SceneError("file:line: what, expected ...") on bad input.
SceneDescription loadScene(const std::string& yaml_path);

}  // namespace nbv
