// One whole iteration of the loop at M3, 512 x 288 on the shipyard (NBV_BENCH_SCENE, else
// scenes/shipyard, else scenes/ci_dock): render depth and labels with the World's renderer, apply
// the sensor's axial noise, segment with the oracle, fuse every pixel into the SemanticMap, plan
// with rrt_nbv and act (fly the first edge, checked by the Bullet referee), with the planner and
// gain settings of scenes/shipyard/run.yaml (Bircher gain, gain range 15 m, extension range 3 m,
// UAV radius 0.6 m, initial_iterations 15, uniform yaw). The episode starts at the scene's start
// pose on an empty map. Prints the median iteration time (wall clock, the phases run on all cores
// where they can) and the median of each phase, for the grid evaluator (the bench's default) and,
// as the baseline in the same run, for the reference (nbvplanner-style) evaluator, and
//   ratio iteration_vs_reference_gain <median baseline iteration / median grid iteration>;
// then the grid run again with the approximate free-space fusion of fusion.free_stride = 2, and
// once more with plan_benchmark's planner (>= 30 nodes, greedy_quantized over 8 yaws).
// `--quick` (or NBV_BENCH_QUICK=1): 12 iterations with the grid, 3 with the reference.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include "../../plugins/gains/bircher/bircher_gain.h"
#include "../../plugins/planners/rrt_nbv/rrt_explorer.h"
#include "../../plugins/segmenters/oracle/oracle.h"
#include "../../plugins/sensors/pinhole_rgbd/pinhole_rgbd.h"
#include "bench_args.h"
#include "loop/frame_fusion.h"
#include "loop/world.h"
#include "map/grid_view_gain.h"
#include "map/map_collision.h"
#include "map/reference_view_gain.h"
#include "map/semantic_map.h"
#include "render/renderer.h"
#include "render/rig.h"

namespace nbv {
namespace {

using Clock = std::chrono::steady_clock;

double msSince(Clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

struct Phases {
  std::vector<double> render, segment, fuse, plan, act, total;
  int collisions = 0;
  std::vector<double> nodes;
};

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.empty() ? 0.0 : v[v.size() / 2];
}

enum class Evaluator { kGrid, kReference };

// `plan_line`: the planner as plan_benchmark runs it (a tree of at least 30 nodes, greedy_quantized
// over 8 yaws) instead of run.yaml's 15 nodes with uniform yaws.
Phases runEpisode(const std::string& scene_path, Evaluator which, int iterations,
                  int free_stride = 1, bool plan_line = false) {
  constexpr double kResolution = 0.4;
  World world(scene_path, kResolution);
  const SceneDescription& scene = world.scene();
  const Rig rig = rigPreset("M3");
  MapConfig config;
  config.resolution = kResolution;
  config.classes = scene.classes;
  SemanticMap map(config);
  MapCollisionChecker collision(map);
  const int k_n = scene.classes.size();

  Services services;
  services.classes = &scene.classes;
  services.rig = &rig;
  services.collision = &collision;
  services.workspace = scene.workspace;
  services.map_resolution = kResolution;
  PinholeRgbd sensor;
  sensor.configure(Params("sensor"), services);
  Oracle oracle;
  oracle.configure(Params("segmenter"), services);
  BircherGain gain;
  gain.configure(Params("gain"), services);
  std::unique_ptr<ViewGain> view;
  if (which == Evaluator::kGrid)
    view = std::make_unique<GridViewGain>(map, rig, gain, scene.workspace);
  else
    view = std::make_unique<ReferenceViewGain>(map, rig, gain, scene.workspace);
  services.view_gain = view.get();
  services.seed = deriveSeed(1, "planner");
  rrt::Settings settings;  // scenes/shipyard/run.yaml
  settings.gain_range = 15.0;
  settings.extension_range = 3.0;
  settings.uav_radius = 0.6;
  if (plan_line) {
    settings.initial_iterations = 30;
    settings.orientation = rrt::Orientation::kGreedyQuantized;
  }
  rrt::Explorer planner(settings, services);
  const InverseModel inverse = sensor.inverseModel();
  RenderOptions render_options;
  render_options.rgb = false;  // the oracle reads labels only

  Phases out;
  Pose pose = scene.start;
  std::vector<Frame> frames;
  FrameFusion fusion;
  for (int it = 0; it < iterations; ++it) {
    const auto t_it = Clock::now();
    auto t0 = Clock::now();
    world.renderer().renderRig(rig, pose, frames, render_options);
    applyRigNoise(sensor, rig, 1, it, frames);
    out.render.push_back(msSince(t0));
    double segment_ms = 0.0, fuse_ms = 0.0;
    for (std::size_t c = 0; c < frames.size(); ++c) {
      t0 = Clock::now();
      fusion.segment(oracle, rig.cameras[c], frames[c], k_n);
      segment_ms += msSince(t0);
      t0 = Clock::now();
      fusion.fuse(map, sensor, inverse, rig.cameras[c], frames[c], 1, free_stride);
      fuse_ms += msSince(t0);
    }
    out.segment.push_back(segment_ms);
    out.fuse.push_back(fuse_ms);
    t0 = Clock::now();
    const PlanResult plan = planner.plan(PlanRequest{pose, it, 0.0});
    out.plan.push_back(msSince(t0));
    out.nodes.push_back(double(planner.tree().size() - 1));
    t0 = Clock::now();
    if (plan.status == PlanStatus::kOk)
      for (const Pose& next : plan.path) {
        if (world.referee().sweepHits(pose.position, next.position, 0.5)) {
          ++out.collisions;
          break;
        }
        pose = next;
      }
    out.act.push_back(msSince(t0));
    out.total.push_back(msSince(t_it));
    if (plan.status == PlanStatus::kNothingToGain) break;
  }
  return out;
}

void print(const char* name, const Phases& p) {
  std::printf(
      "%s: %zu iterations, median %.1f ms (render+noise %.1f, segment %.1f, fuse %.1f, plan %.1f, "
      "act %.2f; medians per phase), %.0f tree nodes, %d referee collisions\n",
      name, p.total.size(), median(p.total), median(p.render), median(p.segment), median(p.fuse),
      median(p.plan), median(p.act), median(p.nodes), p.collisions);
}

void BM_iteration_grid(benchmark::State& state) {
  const std::string scene = bench_args::scenePath();
  for (auto _ : state) benchmark::DoNotOptimize(runEpisode(scene, Evaluator::kGrid, 3).total);
}
BENCHMARK(BM_iteration_grid)->Unit(benchmark::kMillisecond)->Iterations(1);

}  // namespace
}  // namespace nbv

int main(int argc, char** argv) {
  nbv::bench_args::Args args = nbv::bench_args::parse(argc, argv, "--benchmark_min_time=0.01");
  int n = args.argc();
  benchmark::Initialize(&n, args.argv.data());
  benchmark::RunSpecifiedBenchmarks();
  const std::string scene = nbv::bench_args::scenePath();
  std::printf("scene %s, M3 512 x 288, run.yaml planner settings, wall clock\n", scene.c_str());
  const nbv::Phases grid = nbv::runEpisode(scene, nbv::Evaluator::kGrid, args.quick ? 12 : 40);
  nbv::print("grid evaluator", grid);
  const nbv::Phases ref = nbv::runEpisode(scene, nbv::Evaluator::kReference, args.quick ? 3 : 8);
  nbv::print("reference evaluator", ref);
  std::printf("ratio iteration_vs_reference_gain %.2f\n",
              nbv::median(ref.total) / nbv::median(grid.total));
  const nbv::Phases fast =
      nbv::runEpisode(scene, nbv::Evaluator::kGrid, args.quick ? 12 : 40, /*free_stride=*/2);
  nbv::print("grid evaluator, fusion.free_stride 2", fast);
  // The planning time in the loop (warm caches, the map of a real episode) with plan_benchmark's
  // planner settings.
  const nbv::Phases line = nbv::runEpisode(scene, nbv::Evaluator::kGrid, args.quick ? 12 : 40, 1,
                                           /*plan_line=*/true);
  nbv::print("grid evaluator, >= 30 nodes x 8 yaws (greedy_quantized)", line);
  return 0;
}
