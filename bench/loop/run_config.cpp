#include "loop/run_config.h"

#include <filesystem>
#include <map>

#include "plugin/yaml_params.h"
#include "render/rig.h"

namespace nbv {
namespace {

namespace fs = std::filesystem;

class Reader {
 public:
  Reader(std::string file, std::set<std::string> overrides)
      : file_(std::move(file)), overrides_(std::move(overrides)) {}

  std::string where(const YAML::Node& node, const std::string& dotted) const {
    if (overrides_.count(dotted)) return "--set " + dotted;
    return yamlWhere(node, file_);
  }

  // Rejects keys of `node` not in `known`.
  void checkKeys(const YAML::Node& node, const std::string& section,
                 const std::set<std::string>& known) const {
    if (!node.IsMap())
      throw ConfigError(where(node, section) + ": '" + section + "' must be a map");
    for (const auto& kv : node) {
      const std::string key = kv.first.as<std::string>();
      if (!known.count(key)) {
        std::string list;
        for (const auto& k : known) list += (list.empty() ? "" : ", ") + k;
        const std::string dotted = section.empty() ? key : section + "." + key;
        throw ConfigError(where(kv.first, dotted) + ": unknown key '" + dotted +
                          "'; expected one of: " + list);
      }
    }
  }

  template <typename T>
  T get(const YAML::Node& parent, const std::string& key, const std::string& dotted,
        T fallback) const {
    const YAML::Node n = parent[key];
    if (!n) return fallback;
    try {
      return n.as<T>();
    } catch (const YAML::Exception&) {
      throw ConfigError(where(n, dotted) + ": key '" + dotted + "': cannot read '" +
                        (n.IsScalar() ? n.Scalar() : std::string("(non-scalar)")) + "' as " +
                        typeName<T>());
    }
  }

  template <typename T>
  T positive(const YAML::Node& parent, const std::string& key, const std::string& dotted,
             T fallback) const {
    const T v = get<T>(parent, key, dotted, fallback);
    if (!(v > T(0)))
      throw ConfigError(where(parent[key], dotted) + ": key '" + dotted + "' must be > 0, got " +
                        std::to_string(v));
    return v;
  }

  PluginConfig plugin(const YAML::Node& root, const std::string& section,
                      const std::string& fallback_type) const {
    PluginConfig pc;
    const YAML::Node node = root[section];
    pc.where = node ? where(node, section) : file_;
    if (node && !node.IsMap())
      throw ConfigError(pc.where + ": '" + section + "' must be a map with at least 'type'");
    pc.type = node && node["type"] ? get<std::string>(node, "type", section + ".type", "")
                                   : fallback_type;
    if (pc.type.empty()) throw ConfigError(pc.where + ": '" + section + ".type' is required");
    try {
      pc.params = paramsFromYaml(node, file_, section + " '" + pc.type + "'", section, overrides_);
    } catch (const ParamError& e) {
      throw ConfigError(e.what());
    }
    return pc;
  }

  const std::string& file() const { return file_; }

 private:
  template <typename T>
  static const char* typeName() {
    if constexpr (std::is_same_v<T, bool>)
      return "true/false";
    else if constexpr (std::is_integral_v<T>)
      return "an integer";
    else if constexpr (std::is_floating_point_v<T>)
      return "a number";
    else
      return "a string";
  }
  std::string file_;
  std::set<std::string> overrides_;
};

void applyOverride(YAML::Node root, const Override& o) {
  YAML::Node value;
  try {
    value = YAML::Load(o.value);
  } catch (const YAML::Exception& e) {
    throw ConfigError("--set " + o.key + ": cannot parse value '" + o.value + "': " + e.msg);
  }
  std::vector<std::string> parts;
  std::size_t start = 0;
  while (true) {
    const auto dot = o.key.find('.', start);
    parts.push_back(o.key.substr(start, dot - start));
    if (dot == std::string::npos) break;
    start = dot + 1;
  }
  // yaml-cpp nodes are handles: walk down creating maps as needed.
  std::vector<YAML::Node> chain{root};
  for (std::size_t i = 0; i + 1 < parts.size(); ++i) {
    YAML::Node next = chain.back()[parts[i]];
    if (next && !next.IsMap())
      throw ConfigError("--set " + o.key + ": '" + parts[i] + "' is not a section");
    chain.push_back(next);
  }
  chain.back()[parts.back()] = value;
}

}  // namespace

Override parseOverride(const std::string& text) {
  const auto eq = text.find('=');
  if (eq == std::string::npos || eq == 0)
    throw ConfigError("--set '" + text + "': expected key=value, e.g. --set planner.lambda=0.5");
  return {text.substr(0, eq), text.substr(eq + 1)};
}

std::vector<Override> parseOverrides(const std::vector<std::string>& texts) {
  std::vector<Override> out;
  for (const auto& t : texts) out.push_back(parseOverride(t));
  return out;
}

RunConfig loadRunConfig(const std::string& path, const std::vector<Override>& overrides) {
  if (!fs::is_regular_file(path)) throw ConfigError(path + ": no such config file");
  YAML::Node root;
  try {
    root = YAML::LoadFile(path);
  } catch (const YAML::ParserException& e) {
    throw ConfigError(path + ":" + std::to_string(e.mark.line + 1) +
                      ": YAML syntax error: " + e.msg);
  } catch (const YAML::Exception& e) {
    throw ConfigError(path + ": " + e.what());
  }
  if (!root.IsMap()) throw ConfigError(path + ": a run config must be a YAML map");
  std::set<std::string> overridden;
  for (const auto& o : overrides) {
    applyOverride(root, o);
    overridden.insert(o.key);
  }
  Reader r(path, overridden);
  r.checkKeys(root, "",
              {"scene", "seed", "steps", "rig", "map", "uav", "fusion", "view_gain", "render",
               "stop", "output", "sensor", "segmenter", "gain", "planner"});
  RunConfig c;
  c.path = path;
  const std::string scene = r.get<std::string>(root, "scene", "scene", "");
  if (scene.empty()) throw ConfigError(path + ": key 'scene' is required (path to a scene YAML)");
  fs::path sp = fs::path(scene);
  if (sp.is_relative()) sp = fs::absolute(fs::path(path).parent_path() / sp);
  c.scene_path = sp.lexically_normal().string();
  if (!fs::is_regular_file(c.scene_path))
    throw ConfigError(r.where(root["scene"], "scene") + ": scene file not found: " + c.scene_path);
  c.seed = r.get<std::uint64_t>(root, "seed", "seed", 1);
  c.steps = r.positive<int>(root, "steps", "steps", 60);

  if (const auto m = root["map"]) {
    r.checkKeys(m, "map", {"resolution", "occupied_threshold"});
    c.map_resolution = r.positive<double>(m, "resolution", "map.resolution", 0.4);
    c.occupied_threshold = r.get<float>(m, "occupied_threshold", "map.occupied_threshold", 0.7f);
    if (!(c.occupied_threshold > 0.5f && c.occupied_threshold < 1.0f))
      throw ConfigError(r.where(m["occupied_threshold"], "map.occupied_threshold") +
                        ": map.occupied_threshold must be in (0.5, 1)");
  }
  if (const auto u = root["uav"]) {
    r.checkKeys(u, "uav", {"radius", "speed", "yaw_rate"});
    c.uav.radius = r.positive<double>(u, "radius", "uav.radius", c.uav.radius);
    c.uav.speed = r.positive<double>(u, "speed", "uav.speed", c.uav.speed);
    c.uav.yaw_rate = r.positive<double>(u, "yaw_rate", "uav.yaw_rate", c.uav.yaw_rate);
  }
  if (const auto f = root["fusion"]) {
    r.checkKeys(f, "fusion", {"pixel_stride", "free_stride", "traversal"});
    c.fusion_pixel_stride = r.positive<int>(f, "pixel_stride", "fusion.pixel_stride", 1);
    c.fusion_free_stride = r.positive<int>(f, "free_stride", "fusion.free_stride", 1);
    c.fusion_traversal = r.get<std::string>(f, "traversal", "fusion.traversal", c.fusion_traversal);
    if (c.fusion_traversal != "auto" && c.fusion_traversal != "projective" &&
        c.fusion_traversal != "bundles" && c.fusion_traversal != "rays" &&
        c.fusion_traversal != "serial")
      throw ConfigError(r.where(f["traversal"], "fusion.traversal") +
                        ": key 'fusion.traversal': expected 'auto', 'projective', 'bundles', "
                        "'rays' or 'serial', got '" +
                        c.fusion_traversal + "'");
  }
  if (const auto v = root["view_gain"]) {
    r.checkKeys(v, "view_gain", {"evaluator", "ray_stride", "angular_step"});
    c.view_gain_evaluator =
        r.get<std::string>(v, "evaluator", "view_gain.evaluator", c.view_gain_evaluator);
    if (c.view_gain_evaluator != "grid" && c.view_gain_evaluator != "panorama" &&
        c.view_gain_evaluator != "pixel_rays")
      throw ConfigError(
          r.where(v["evaluator"], "view_gain.evaluator") +
          ": key 'view_gain.evaluator': expected 'grid', 'panorama' or 'pixel_rays', got '" +
          c.view_gain_evaluator + "'");
    c.view_gain_ray_stride = r.positive<int>(v, "ray_stride", "view_gain.ray_stride", 8);
    if (v["angular_step"])
      c.view_gain_angular_step =
          r.positive<double>(v, "angular_step", "view_gain.angular_step", 0.025);
  }
  if (const auto v = root["render"]) {
    r.checkKeys(v, "render", {"style", "shadows"});
    c.rgb_style = r.get<std::string>(v, "style", "render.style", c.rgb_style);
    if (c.rgb_style != "A" && c.rgb_style != "B")
      throw ConfigError(r.where(v["style"], "render.style") +
                        ": key 'render.style': expected 'A' or 'B', got '" + c.rgb_style + "'");
    c.rgb_shadows = r.get<bool>(v, "shadows", "render.shadows", c.rgb_shadows);
  }
  if (const auto s = root["stop"]) {
    r.checkKeys(s, "stop", {"max_stuck_steps"});
    c.max_stuck_steps = r.positive<int>(s, "max_stuck_steps", "stop.max_stuck_steps", 30);
  }
  if (const auto o = root["output"]) {
    r.checkKeys(o, "output", {"images"});
    c.write_images = r.get<bool>(o, "images", "output.images", false);
  }
  const YAML::Node rig = root["rig"] ? root["rig"] : YAML::Node("M3");
  try {
    c.rig = rigFromYaml(rig, root["rig"] ? r.where(rig, "rig") : path);
  } catch (const std::exception& e) {
    throw ConfigError(e.what());
  }
  c.sensor = r.plugin(root, "sensor", "pinhole_rgbd");
  c.segmenter = r.plugin(root, "segmenter", "oracle");
  c.gain = r.plugin(root, "gain", "bircher");
  c.planner = r.plugin(root, "planner", "rrt_nbv");
  c.resolved = root;
  return c;
}

}  // namespace nbv
