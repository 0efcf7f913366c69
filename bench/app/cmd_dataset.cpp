// nbv-bench dataset CONFIG --views N --out DIR [--style A|B] [--seed S] [--set k=v]... [--force]:
// N viewpoints (an inspection route around the vessel at several heights, then random poses in the
// workspace, all collision-free for the UAV sphere) x every camera of the rig, in the format of
// README "Dataset format". Same arguments, same bytes.
#include <unistd.h>

#include <chrono>
#include <cstdio>

#include "app/commands.h"
#include "app/render_setup.h"
#include "loop/dataset_writer.h"

namespace nbv::cli {
namespace {

using Clock = std::chrono::steady_clock;

struct DatasetArgs {
  std::string config;
  std::vector<std::string> sets;
  int views = 0;
  std::string out;
  std::string style;  // empty: the config's render.style
  std::int64_t seed = -1;
  bool force = false;
};

double secondsSince(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

int datasetCommand(const DatasetArgs& a, const Common& common) {
  const auto t0 = Clock::now();
  if (a.views < 1)
    throw ConfigError("--views " + std::to_string(a.views) + ": expected a number of views >= 1");
  if (!a.style.empty()) styleArgument(a.style, "--style");
  if (a.out.empty()) throw ConfigError("dataset: no output folder given (--out DIR)");
  RenderSetup s = loadRenderSetup(a.config, a.sets);

  ImageOutput out;
  out.out_dir = a.out;
  out.force = a.force;
  out.style = a.style.empty() ? styleArgument(s.config.rgb_style, "render.style")
                              : styleArgument(a.style, "--style");
  out.seed = a.seed >= 0 ? std::uint64_t(a.seed) : s.config.seed;
  out.shadows = s.config.rgb_shadows;
  out.scene_path = s.config.scene_path;

  ViewSamplingOptions sampling;
  sampling.views = a.views;
  sampling.seed = out.seed;
  const auto t_views = Clock::now();
  const std::vector<DatasetView> views = sampleDatasetViews(s.world->scene(), *s.checker, sampling);
  const double sample_s = secondsSince(t_views);

  const bool tty = ::isatty(STDERR_FILENO);
  const int every = std::max(1, a.views / 10);
  const auto t_write = Clock::now();
  writeDataset(out, s.world->renderer(), s.world->scene(), s.config.rig, views,
               [&](int done, int total) {
                 if (common.quiet) return;
                 if (tty)
                   std::fprintf(stderr, "\r[%d/%d] views", done, total);
                 else if (done % every == 0 || done == total)
                   std::fprintf(stderr, "[info] %d/%d views\n", done, total);
               });
  if (tty && !common.quiet) std::fprintf(stderr, "\n");
  int route = 0;
  for (const auto& v : views) route += v.on_route;
  std::printf(
      "dataset: %d views (%d on the route, %d random) x %zu cameras -> %s in %.1f s "
      "(views %.2f s, render and write %.1f s)\n",
      a.views, route, a.views - route, s.config.rig.cameras.size(), a.out.c_str(), secondsSince(t0),
      sample_s, secondsSince(t_write));
  return 0;
}

}  // namespace

Action addDatasetCommand(CLI::App& app, Common& common) {
  auto args = std::make_shared<DatasetArgs>();
  CLI::App* sub =
      app.add_subcommand("dataset", "render a seeded image dataset (RGB, labels, depth, manifest)");
  sub->add_option("config", args->config, "run configuration YAML (scene and rig)")
      ->required()
      ->type_name("CONFIG");
  sub->add_option("--views", args->views, "number of viewpoints (each x every camera)")
      ->required()
      ->type_name("N");
  sub->add_option("--out", args->out, "output folder")->required()->type_name("DIR");
  sub->add_option("--style", args->style,
                  "RGB look: A (training) or B (domain gap); default: "
                  "the config's render.style")
      ->type_name("A|B");
  sub->add_option("--seed", args->seed,
                  "seed of the views and their light and colours (default: "
                  "the config's seed)")
      ->type_name("S");
  sub->add_option("--set", args->sets, "override a config key, e.g. --set rig=M5")
      ->type_name("KEY=VALUE");
  sub->add_flag("--force", args->force, "replace a previous dataset in the output folder");
  return [args, &common] { return datasetCommand(*args, common); };
}

}  // namespace nbv::cli
