// The plugins this build made (NBV_PLUGIN_DIR), scanned once per test binary.
#pragma once

#include "plugin/plugin_registry.h"

namespace nbv::test {

inline const PluginRegistry& builtPlugins() {
  static PluginRegistry* r = [] {
    auto* reg = new PluginRegistry();
    reg->scan({NBV_PLUGIN_DIR});
    return reg;
  }();
  return *r;
}

}  // namespace nbv::test
