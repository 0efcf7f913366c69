// Plugin discovery and loading (Boost.DLL). A plugin library is a file nbv_*.so exporting the
// alias `nbv_plugin_info`; the registry reads that first and refuses a kind API or build
// fingerprint that differs from the host's. Libraries are never unloaded, so no plugin object can
// outlive its code.
#pragma once

#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include <nbv/abi.h>

namespace nbv {

class PluginError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct PluginEntry {
  std::string path;
  const PluginInfo* info = nullptr;
  PluginKind kind() const { return PluginKind(info->kind); }
  std::string name() const { return info->name; }
};

struct RejectedPlugin {
  std::string path;
  std::string reason;
};

// The API number the host expects for each kind.
std::uint32_t hostApi(PluginKind kind);

// Why a plugin's info does not match the host, or "" when it does.
std::string abiMismatch(const PluginInfo& info, const char* host_fingerprint = NBV_BUILD_FINGERPRINT);

class PluginRegistry {
 public:
  // Loads every nbv_*.so in the folders, in order; the first plugin of a kind and name wins.
  // Folders that do not exist are skipped; --plugin-dir folders should be checked by the caller.
  void scan(const std::vector<std::string>& dirs);
  // Loads one library file. Returns false and records the reason if it is not a usable plugin.
  bool load(const std::string& path);

  // The plugin of that kind and name; throws PluginError listing the available ones otherwise.
  const PluginEntry& find(PluginKind kind, const std::string& name) const;
  std::vector<const PluginEntry*> list(PluginKind kind) const;
  const std::vector<PluginEntry>& all() const { return entries_; }
  const std::vector<RejectedPlugin>& rejected() const { return rejected_; }
  const std::vector<std::string>& warnings() const { return warnings_; }

 private:
  std::vector<PluginEntry> entries_;
  std::vector<RejectedPlugin> rejected_;
  std::vector<std::string> warnings_;
};

// Folders searched by default: <exe dir>/plugins, <exe dir>/../<libdir>/nbv_bench/plugins and the
// entries of $NBV_PLUGIN_PATH (colon-separated).
std::vector<std::string> defaultPluginDirs();

// Deletes a plugin object through the plugin's own destroy function.
struct PluginDeleter {
  void (*destroy)(void*) = nullptr;
  void* raw = nullptr;
  template <typename T>
  void operator()(T*) const {
    if (destroy && raw) destroy(raw);
  }
};

template <typename Interface>
using PluginPtr = std::unique_ptr<Interface, PluginDeleter>;

// Creates an object of the plugin. The caller names the interface matching the entry's kind.
template <typename Interface>
PluginPtr<Interface> createPlugin(const PluginEntry& entry) {
  void* raw = entry.info->create();
  if (!raw) throw PluginError("plugin '" + entry.name() + "' (" + entry.path + "): create() returned null");
  return PluginPtr<Interface>(static_cast<Interface*>(raw), PluginDeleter{entry.info->destroy, raw});
}

}  // namespace nbv
