// The plugin folders a command searches: --plugin-dir first (each must exist), then the defaults.
#pragma once

#include <string>
#include <vector>

#include "plugin/plugin_registry.h"

namespace nbv::cli {

// Throws std::runtime_error when a --plugin-dir does not exist. Prints rejected plugins found in
// --plugin-dir folders (those were asked for explicitly) unless quiet.
PluginRegistry loadRegistry(const std::vector<std::string>& plugin_dirs, bool quiet);

}  // namespace nbv::cli
