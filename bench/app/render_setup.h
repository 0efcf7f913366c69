// What `render` and `dataset` share: the run config (with --set overrides, as `run` reads it), the
// ground-truth world, a pose checker for the UAV sphere, and argument parsing that turns bad text
// into ConfigErrors (exit 2).
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "loop/dataset_views.h"
#include "loop/run_config.h"
#include "loop/world.h"
#include "render/appearance.h"

namespace nbv::cli {

struct RenderSetup {
  RunConfig config;
  std::unique_ptr<World> world;
  std::unique_ptr<PoseChecker> checker;
};

RenderSetup loadRenderSetup(const std::string& config_path, const std::vector<std::string>& sets);

// "A" / "B"; anything else is a ConfigError naming the option.
RgbStyle styleArgument(const std::string& text, const std::string& option);

// "x,y,z,yaw_deg" (metres, degrees) -> Pose; a ConfigError saying what is expected otherwise.
Pose poseArgument(const std::string& text);

}  // namespace nbv::cli
