// JSON output files (nlohmann::json), written atomically with a trailing newline.
#pragma once

#include <nlohmann/json.hpp>
#include <yaml-cpp/yaml.h>

#include <string>

namespace nbv {

void writeJson(const std::string& path, const nlohmann::json& value);
nlohmann::json readJson(const std::string& path);  // throws std::runtime_error naming the file

// A YAML tree as JSON: scalars that read as numbers or booleans become numbers or booleans.
nlohmann::json yamlToJson(const YAML::Node& node);

}  // namespace nbv
