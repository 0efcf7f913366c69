#include "app/plugin_dirs.h"

#include <cstdio>
#include <filesystem>
#include <stdexcept>

namespace nbv::cli {

PluginRegistry loadRegistry(const std::vector<std::string>& plugin_dirs, bool quiet) {
  PluginRegistry registry;
  for (const auto& d : plugin_dirs)
    if (!std::filesystem::is_directory(d))
      throw PluginError("--plugin-dir " + d + ": no such folder");
  std::vector<std::string> dirs = plugin_dirs;
  for (const auto& d : defaultPluginDirs()) dirs.push_back(d);
  registry.scan(dirs);
  if (!quiet) {
    for (const auto& r : registry.rejected())
      std::fprintf(stderr, "[warning] plugin %s not loaded: %s\n", r.path.c_str(), r.reason.c_str());
    for (const auto& w : registry.warnings()) std::fprintf(stderr, "[warning] %s\n", w.c_str());
  }
  return registry;
}

}  // namespace nbv::cli
