// Reading one mesh file through assimp into plain triangle parts, with what the file declares
// about its own unit and up axis. Internal to the scene loader.
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

namespace nbv {

struct MeshPart {
  // Names that class rules are matched against, most specific first: the node, its ancestors
  // (root excluded), then the assimp mesh name.
  std::vector<std::string> names;
  std::vector<Eigen::Vector3d> vertices;  // node transforms applied, in `applied_unit` metres
  std::vector<Eigen::Vector3i> triangles;
};

struct ImportedMesh {
  std::vector<MeshPart> parts;
  // Metres per unit of `parts` coordinates as assimp left them: assimp 5.2's COLLADA importer
  // always bakes <unit meter="..."> into the root node, so for .dae this is the declared unit.
  double applied_unit = 1.0;
  bool declares_unit = false;  // the file states its unit (COLLADA <unit>)
  char up = 'z';               // the up axis the coordinates are in ('x', 'y' or 'z')
  bool declares_up = false;    // the format or file fixes the up axis (COLLADA, glTF)
};

// File extensions loadMeshFile accepts, lower case without the dot.
const std::vector<std::string>& supportedMeshExtensions();

// Throws std::runtime_error with assimp's message when the file cannot be read.
ImportedMesh loadMeshFile(const std::string& path, const std::string& bytes);

}  // namespace nbv
