// assimp 5.2 facts this file relies on (checked by scene_loader_test with tiny .dae files):
// - The COLLADA importer multiplies <unit meter="..."> into the root node transform and reports
//   no "UnitScaleFactor" metadata (the FBX importer does), and 5.2 has no switch to skip it.
//   So for .dae the coordinates come out in metres and we record the declared unit as applied.
// - It also rotates Z_UP/X_UP files to Y-up in the root node unless
//   AI_CONFIG_IMPORT_COLLADA_IGNORE_UP_DIRECTION is set. We set it and read <up_axis> from the
//   file ourselves, so the scene's `up:` key means the same thing for every format.
// - OBJ, STL and PLY carry neither unit nor up axis; glTF is metres and Y-up by its spec.
#include "scene/mesh_import.h"

#include <assimp/config.h>
#include <assimp/postprocess.h>
#include <assimp/scene.h>

#include <Eigen/LU>
#include <algorithm>
#include <assimp/Importer.hpp>
#include <cctype>
#include <filesystem>
#include <stdexcept>

namespace nbv {
namespace {

std::string lowerExtension(const std::string& path) {
  std::string ext = std::filesystem::path(path).extension().string();
  if (!ext.empty() && ext[0] == '.') ext.erase(0, 1);
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return std::tolower(c); });
  return ext;
}

// The value of attribute `name` in the first `<tag ...>` of `text`, or "" when absent.
std::string attribute(const std::string& text, const std::string& tag, const std::string& name) {
  const std::size_t open = text.find("<" + tag);
  if (open == std::string::npos) return "";
  const std::size_t close = text.find('>', open);
  const std::string element = text.substr(open, close == std::string::npos ? close : close - open);
  std::size_t at = element.find(name);
  while (at != std::string::npos) {
    std::size_t i = at + name.size();
    while (i < element.size() && std::isspace(static_cast<unsigned char>(element[i]))) ++i;
    const bool starts_word = at > 0 && std::isspace(static_cast<unsigned char>(element[at - 1]));
    if (starts_word && i < element.size() && element[i] == '=') {
      ++i;
      while (i < element.size() && std::isspace(static_cast<unsigned char>(element[i]))) ++i;
      if (i < element.size() && (element[i] == '"' || element[i] == '\'')) {
        const std::size_t end = element.find(element[i], i + 1);
        if (end != std::string::npos) return element.substr(i + 1, end - i - 1);
      }
    }
    at = element.find(name, at + 1);
  }
  return "";
}

// The document's own <asset> is the first child of <COLLADA>, so the first <asset> block is it.
void scanColladaAsset(const std::string& bytes, ImportedMesh& out) {
  // COLLADA's default up axis is Y when <up_axis> is absent.
  out.up = 'y';
  out.declares_up = true;
  const std::size_t begin = bytes.find("<asset");
  if (begin == std::string::npos) return;
  std::size_t end = bytes.find("</asset>", begin);
  if (end == std::string::npos) end = std::min(bytes.size(), begin + 4096);
  const std::string asset = bytes.substr(begin, end - begin);
  const std::string meter = attribute(asset, "unit", "meter");
  if (!meter.empty()) {
    try {
      const double m = std::stod(meter);
      if (m > 0.0) {
        out.applied_unit = m;
        out.declares_unit = true;
      }
    } catch (const std::exception&) {
      // assimp ignores an unreadable unit too; keep 1.0.
    }
  }
  const std::size_t up = asset.find("<up_axis>");
  if (up != std::string::npos) {
    std::size_t i = up + 9;
    while (i < asset.size() && std::isspace(static_cast<unsigned char>(asset[i]))) ++i;
    if (i + 3 <= asset.size() && asset.compare(i + 1, 3, "_UP") == 0 &&
        std::string("XYZxyz").find(asset[i]) != std::string::npos)
      out.up = char(std::tolower(static_cast<unsigned char>(asset[i])));
  }
}

Eigen::Matrix4d toEigen(const aiMatrix4x4& a) {
  Eigen::Matrix4d m;
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) m(r, c) = a[r][c];
  return m;
}

void collect(const aiScene* scene, const aiNode* node, const Eigen::Matrix4d& parent,
             std::vector<std::string> names, bool is_root, ImportedMesh& out) {
  const Eigen::Matrix4d world = parent * toEigen(node->mTransformation);
  if (!is_root && node->mName.length > 0) names.insert(names.begin(), node->mName.C_Str());
  const bool mirrored = world.topLeftCorner<3, 3>().determinant() < 0.0;
  for (unsigned i = 0; i < node->mNumMeshes; ++i) {
    const aiMesh* mesh = scene->mMeshes[node->mMeshes[i]];
    MeshPart part;
    part.names = names;
    if (mesh->mName.length > 0) part.names.push_back(mesh->mName.C_Str());
    part.vertices.reserve(mesh->mNumVertices);
    for (unsigned v = 0; v < mesh->mNumVertices; ++v) {
      const aiVector3D& p = mesh->mVertices[v];
      part.vertices.push_back((world * Eigen::Vector4d(p.x, p.y, p.z, 1.0)).head<3>());
    }
    part.triangles.reserve(mesh->mNumFaces);
    for (unsigned f = 0; f < mesh->mNumFaces; ++f) {
      const aiFace& face = mesh->mFaces[f];
      if (face.mNumIndices != 3) continue;  // points and lines have no surface
      const int a = int(face.mIndices[0]), b = int(face.mIndices[1]), c = int(face.mIndices[2]);
      part.triangles.emplace_back(a, mirrored ? c : b, mirrored ? b : c);
    }
    if (!part.triangles.empty()) out.parts.push_back(std::move(part));
  }
  for (unsigned c = 0; c < node->mNumChildren; ++c)
    collect(scene, node->mChildren[c], world, names, false, out);
}

}  // namespace

const std::vector<std::string>& supportedMeshExtensions() {
  static const std::vector<std::string> kExt = {"obj", "stl", "ply", "dae", "gltf", "glb"};
  return kExt;
}

ImportedMesh loadMeshFile(const std::string& path, const std::string& bytes) {
  ImportedMesh out;
  const std::string ext = lowerExtension(path);
  if (ext == "dae") scanColladaAsset(bytes, out);
  if (ext == "gltf" || ext == "glb") {
    out.up = 'y';
    out.declares_up = true;
  }

  Assimp::Importer importer;
  importer.SetPropertyBool(AI_CONFIG_IMPORT_COLLADA_IGNORE_UP_DIRECTION, true);
  // Points and lines are dropped by collect(); no need for aiProcess_SortByPType.
  const aiScene* scene =
      importer.ReadFile(path, aiProcess_Triangulate | aiProcess_JoinIdenticalVertices);
  if (scene == nullptr || scene->mRootNode == nullptr)
    throw std::runtime_error(importer.GetErrorString());
  collect(scene, scene->mRootNode, Eigen::Matrix4d::Identity(), {}, true, out);
  return out;
}

}  // namespace nbv
