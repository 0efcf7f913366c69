// Builds a plugin's Params from its YAML node: nested maps become dotted keys, sequences of
// scalars become lists, and every value remembers "file:line" (or "--set key") for errors.
#pragma once

#include <yaml-cpp/yaml.h>

#include <set>
#include <string>

#include <nbv/params.h>

namespace nbv {

// `skip` lists top-level keys that belong to the host (e.g. "type"). `prefix` is the dotted path
// of `node` in the config (used to recognise --set overrides, which have no line numbers).
Params paramsFromYaml(const YAML::Node& node, const std::string& file, const std::string& context,
                      const std::string& prefix, const std::set<std::string>& overrides,
                      const std::set<std::string>& skip = {"type"});

// "file:line" of a node (yaml-cpp marks are 0-based), or "file" when the node has no mark.
std::string yamlWhere(const YAML::Node& node, const std::string& file);

}  // namespace nbv
