// nbv-bench render CONFIG --pose x,y,z,yaw_deg --out DIR [--style A|B] [--seed S] [--set k=v]...
//   [--force]: the rig's images at one pose (RGB, raw label ids, label palette, 16-bit depth in
//   mm) and render.json. A pose outside the workspace is an error; one in contact with the scene
//   or inside a solid renders anyway (looking at walls from inside is sometimes the point) with a
//   warning.
#include <cstdio>

#include "app/commands.h"
#include "app/render_setup.h"
#include "loop/dataset_writer.h"

namespace nbv::cli {
namespace {

struct RenderArgs {
  std::string config;
  std::vector<std::string> sets;
  std::string pose;
  std::string out;
  std::string style;  // empty: the config's render.style
  std::int64_t seed = -1;
  bool force = false;
};

std::string boundsText(const Bounds& b) {
  char buf[160];
  std::snprintf(buf, sizeof(buf), "[%g, %g, %g] .. [%g, %g, %g]", b.min.x(), b.min.y(), b.min.z(),
                b.max.x(), b.max.y(), b.max.z());
  return buf;
}

int renderCommand(const RenderArgs& a, const Common& common) {
  const Pose pose = poseArgument(a.pose);
  const RgbStyle style = styleArgument(a.style.empty() ? "A" : a.style, "--style");
  if (a.out.empty()) throw ConfigError("render: no output folder given (--out DIR)");
  RenderSetup s = loadRenderSetup(a.config, a.sets);
  const SceneDescription& scene = s.world->scene();
  if (!scene.workspace.contains(pose.position))
    throw ConfigError("--pose " + a.pose + ": position outside the workspace " +
                      boundsText(scene.workspace) + " of scene '" + scene.name + "'");
  std::vector<std::string> warnings;
  char radius[32];
  std::snprintf(radius, sizeof(radius), "%g", s.config.uav.radius);
  if (s.checker->overlaps(pose.position))
    warnings.push_back("pose " + a.pose + " is in collision: a UAV sphere of radius " + radius +
                       " m there touches the scene");
  if (s.checker->insideSolid(pose.position))
    warnings.push_back("pose " + a.pose + " lies inside a closed object");
  for (const auto& w : warnings)
    std::fprintf(stderr, "nbv-bench: warning: %s (rendered anyway)\n", w.c_str());

  ImageOutput out;
  out.out_dir = a.out;
  out.force = a.force;
  out.style = a.style.empty() ? styleArgument(s.config.rgb_style, "render.style") : style;
  out.seed = a.seed >= 0 ? std::uint64_t(a.seed) : s.config.seed;
  out.shadows = s.config.rgb_shadows;
  out.scene_path = s.config.scene_path;
  writeRenderFolder(out, s.world->renderer(), scene, s.config.rig, pose, warnings);
  if (!common.quiet)
    std::printf("render: %zu cameras at %s -> %s\n", s.config.rig.cameras.size(), a.pose.c_str(),
                a.out.c_str());
  return 0;
}

}  // namespace

Action addRenderCommand(CLI::App& app, Common& common) {
  auto args = std::make_shared<RenderArgs>();
  CLI::App* sub = app.add_subcommand("render", "render the rig's images at one pose");
  sub->add_option("config", args->config, "run configuration YAML (scene and rig)")
      ->required()
      ->type_name("CONFIG");
  sub->add_option("--pose", args->pose, "UAV pose: x,y,z in metres and yaw in degrees")
      ->required()
      ->type_name("X,Y,Z,YAW_DEG");
  sub->add_option("--out", args->out, "output folder")->required()->type_name("DIR");
  sub->add_option("--style", args->style,
                  "RGB look: A (training) or B (domain gap); default: "
                  "the config's render.style")
      ->type_name("A|B");
  sub->add_option("--seed", args->seed, "appearance seed (default: the config's seed)")
      ->type_name("S");
  sub->add_option("--set", args->sets, "override a config key, e.g. --set rig=M5")
      ->type_name("KEY=VALUE");
  sub->add_flag("--force", args->force, "replace a previous render in the output folder");
  return [args, &common] { return renderCommand(*args, common); };
}

}  // namespace nbv::cli
