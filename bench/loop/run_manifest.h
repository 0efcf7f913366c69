// What a run records about itself: manifest.json (how it was made) and summary.json (the
// paper's table figures for this run), so a sweep can be aggregated from the files alone.
#pragma once

#include <nlohmann/json.hpp>

#include <string>
#include <vector>

#include "loop/run_config.h"
#include "map/semantic_map.h"
#include "metrics/table.h"
#include "plugin/plugin_registry.h"
#include "scene/scene.h"
#include "scene/surface_voxels.h"

namespace nbv {

struct PluginUse {
  std::string kind;
  std::string type;
  std::string version;
  std::string path;
  nlohmann::json params;  // every parameter the plugin read, with the value in effect
};

// Column-friendly class or key name: "Harbor wall" -> "harbor_wall".
std::string columnName(const std::string& name);

// A camera's image size, pinhole parameters and range, as JSON (manifest, render.json).
nlohmann::json intrinsicsJson(const CameraIntrinsics& k);

PluginUse describePlugin(const PluginRegistry& registry, const std::string& kind,
                         const PluginConfig& config);

nlohmann::json buildManifest(const RunConfig& config, const SceneDescription& scene,
                             const std::vector<PluginUse>& plugins, const std::string& command_line);

nlohmann::json buildSummary(const RunConfig& config, const SceneDescription& scene,
                            const std::vector<PluginUse>& plugins, const std::string& inverse_model,
                            const Table& metrics, const MapCounts& initial,
                            const std::string& stop_reason, const SurfaceVoxels& surface);

}  // namespace nbv
