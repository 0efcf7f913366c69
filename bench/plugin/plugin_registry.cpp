#include "plugin/plugin_registry.h"

#include <boost/dll/runtime_symbol_info.hpp>
#include <boost/dll/shared_library.hpp>
#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <sstream>

#include <nbv/gain_function.h>
#include <nbv/planner.h>
#include <nbv/segmenter.h>
#include <nbv/sensor_model.h>

namespace nbv {
namespace {

namespace fs = std::filesystem;

// Loaded libraries live until the process exits (intentionally never freed): objects created by
// a plugin may be destroyed late, and their code must still be mapped then.
std::vector<boost::dll::shared_library>& keepAlive() {
  static auto* libs = new std::vector<boost::dll::shared_library>();
  return *libs;
}

std::map<std::string, std::string> splitFingerprint(const std::string& s) {
  std::map<std::string, std::string> out;
  std::stringstream ss(s);
  std::string item;
  while (std::getline(ss, item, ';')) {
    const auto eq = item.find('=');
    if (eq != std::string::npos) out[item.substr(0, eq)] = item.substr(eq + 1);
  }
  return out;
}

bool validKind(std::uint32_t kind) { return kind >= 1 && kind <= 4; }

}  // namespace

std::uint32_t hostApi(PluginKind kind) {
  switch (kind) {
    case PluginKind::kSensorModel: return kSensorModelApi;
    case PluginKind::kSegmenter: return kSegmenterApi;
    case PluginKind::kGainFunction: return kGainFunctionApi;
    case PluginKind::kPlanner: return kPlannerApi;
  }
  return 0;
}

std::string abiMismatch(const PluginInfo& info, const char* host_fingerprint) {
  if (info.info_version != kPluginInfoVersion)
    return "plugin info layout " + std::to_string(info.info_version) + ", host expects " +
           std::to_string(kPluginInfoVersion);
  if (!validKind(info.kind)) return "unknown plugin kind " + std::to_string(info.kind);
  const auto kind = PluginKind(info.kind);
  if (info.api != hostApi(kind))
    return std::string(kindName(kind)) + " API " + std::to_string(info.api) + ", host has " +
           std::to_string(hostApi(kind));
  const std::string theirs = info.fingerprint ? info.fingerprint : "";
  if (theirs == host_fingerprint) return "";
  const auto a = splitFingerprint(theirs), b = splitFingerprint(host_fingerprint);
  std::string diff;
  for (const auto& [key, host_value] : b) {
    auto it = a.find(key);
    const std::string plugin_value = it == a.end() ? "(missing)" : it->second;
    if (plugin_value != host_value)
      diff += (diff.empty() ? "" : ", ") + key + " plugin " + plugin_value + " vs host " + host_value;
  }
  return "build fingerprint differs: " + (diff.empty() ? theirs : diff);
}

bool PluginRegistry::load(const std::string& path) {
  boost::dll::shared_library lib;
  try {
    lib.load(path, boost::dll::load_mode::rtld_now | boost::dll::load_mode::rtld_local);
  } catch (const std::exception& e) {
    rejected_.push_back({path, std::string("cannot load: ") + e.what()});
    return false;
  }
  if (!lib.has("nbv_plugin_info")) {
    rejected_.push_back({path, "no nbv_plugin_info export (not built with an NBV_*_PLUGIN macro)"});
    return false;
  }
  const PluginInfo* info = nullptr;
  try {
    info = lib.get_alias<PluginInfoFn>("nbv_plugin_info")();
  } catch (const std::exception& e) {
    rejected_.push_back({path, std::string("nbv_plugin_info failed: ") + e.what()});
    return false;
  }
  if (!info) {
    rejected_.push_back({path, "nbv_plugin_info returned null"});
    return false;
  }
  if (const std::string why = abiMismatch(*info); !why.empty()) {
    rejected_.push_back({path, "plugin '" + std::string(info->name ? info->name : "?") +
                                   "' refused: " + why});
    return false;
  }
  for (const auto& e : entries_)
    if (e.info->kind == info->kind && e.name() == info->name) {
      warnings_.push_back(std::string(kindName(PluginKind(info->kind))) + " '" + info->name +
                          "' in " + path + " ignored: already loaded from " + e.path);
      return false;
    }
  keepAlive().push_back(std::move(lib));
  entries_.push_back({path, info});
  return true;
}

void PluginRegistry::scan(const std::vector<std::string>& dirs) {
  for (const auto& dir : dirs) {
    std::error_code ec;
    if (!fs::is_directory(dir, ec)) continue;
    std::vector<std::string> files;
    for (const auto& f : fs::directory_iterator(dir, ec)) {
      const std::string name = f.path().filename().string();
      if (f.is_regular_file() && name.rfind("nbv_", 0) == 0 && f.path().extension() == ".so")
        files.push_back(f.path().string());
    }
    std::sort(files.begin(), files.end());  // deterministic order
    for (const auto& f : files) load(f);
  }
}

const PluginEntry& PluginRegistry::find(PluginKind kind, const std::string& name) const {
  for (const auto& e : entries_)
    if (e.kind() == kind && e.name() == name) return e;
  std::string known;
  for (const auto* e : list(kind)) known += (known.empty() ? "" : ", ") + e->name();
  throw PluginError("unknown " + std::string(kindName(kind)) + " type '" + name +
                    "'; available: " + (known.empty() ? "(none found)" : known));
}

std::vector<const PluginEntry*> PluginRegistry::list(PluginKind kind) const {
  std::vector<const PluginEntry*> out;
  for (const auto& e : entries_)
    if (e.kind() == kind) out.push_back(&e);
  std::sort(out.begin(), out.end(),
            [](const PluginEntry* a, const PluginEntry* b) { return a->name() < b->name(); });
  return out;
}

std::vector<std::string> defaultPluginDirs() {
  std::vector<std::string> dirs;
  const fs::path exe_dir = boost::dll::program_location().parent_path().string();
  dirs.push_back((exe_dir / "plugins").string());
  dirs.push_back((exe_dir / ".." / NBV_INSTALL_PLUGIN_SUBDIR).lexically_normal().string());
  if (const char* env = std::getenv("NBV_PLUGIN_PATH")) {
    std::stringstream ss(env);
    std::string item;
    while (std::getline(ss, item, ':'))
      if (!item.empty()) dirs.push_back(item);
  }
  return dirs;
}

}  // namespace nbv
