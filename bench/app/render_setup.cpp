#include "app/render_setup.h"

#include <cmath>
#include <sstream>
#include <stdexcept>

namespace nbv::cli {

RenderSetup loadRenderSetup(const std::string& config_path, const std::vector<std::string>& sets) {
  RenderSetup s;
  s.config = loadRunConfig(config_path, parseOverrides(sets));
  s.world = std::make_unique<World>(s.config.scene_path, s.config.map_resolution);
  s.checker = std::make_unique<PoseChecker>(s.world->scene(), s.world->referee(),
                                            s.world->embree(), s.config.uav.radius);
  return s;
}

RgbStyle styleArgument(const std::string& text, const std::string& option) {
  try {
    return parseRgbStyle(text);
  } catch (const std::exception&) {
    throw ConfigError(option + " '" + text +
                      "': unknown style; expected A (training look) or B "
                      "(the domain-gap look)");
  }
}

Pose poseArgument(const std::string& text) {
  const std::string expected =
      "--pose '" + text + "': expected x,y,z,yaw_deg (metres, degrees), e.g. --pose 5,0,4,90";
  std::vector<double> values;
  std::stringstream ss(text);
  std::string item;
  while (std::getline(ss, item, ',')) {
    std::size_t used = 0;
    double v = 0.0;
    try {
      v = std::stod(item, &used);
    } catch (const std::exception&) {
      throw ConfigError(expected);
    }
    if (item.find_first_not_of(" \t", used) != std::string::npos || !std::isfinite(v))
      throw ConfigError(expected);
    values.push_back(v);
  }
  if (values.size() != 4 || (!text.empty() && text.back() == ',')) throw ConfigError(expected);
  Pose pose;
  pose.position = Vec3(values[0], values[1], values[2]);
  pose.yaw = values[3] * M_PI / 180.0;
  return pose;
}

}  // namespace nbv::cli
