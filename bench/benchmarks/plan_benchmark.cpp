// rrt_nbv planning time per iteration on a partly mapped map of a real scene (the map of
// gain_benchmark), M3, gain range 8 m, a tree of at least 30 nodes, greedy_quantized orientation
// over 8 yaws, the grid evaluator, semantic gain with vessel_bias. Prints the median plan time and
//   ratio plan_grid_vs_reference <reference-evaluator plan time / grid plan time>.
//
// Map and poses: see benchmark_map.h. `--quick` (or NBV_BENCH_QUICK=1) plans fewer times.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <numbers>
#include <string>
#include <vector>

#include "../../plugins/gains/bircher/bircher_gain.h"
#include "../../plugins/gains/semantic/semantic_gain.h"
#include "loop/world.h"
#include "../../plugins/planners/rrt_nbv/rrt_explorer.h"
#include "map/grid_view_gain.h"
#include "map/map_collision.h"
#include "map/log_odds.h"
#include "map/panorama_view_gain.h"
#include "map/reference_view_gain.h"
#include "map/semantic_map.h"
#include "render/renderer.h"
#include "render/rig.h"
#include "benchmark_map.h"

namespace nbv {
namespace {

using namespace bench_map;  // NOLINT: the shared map fixture



double planMs(const ViewGain& view, std::uint64_t seed, int plans) {
  Setup& s = setup();
  MapCollisionChecker collision(*s.map);
  Services services;
  services.collision = &collision;
  services.view_gain = &view;
  services.workspace = s.workspace;
  services.seed = seed;
  rrt::Settings settings;
  settings.initial_iterations = 30;
  settings.gain_range = kGainRange;
  settings.orientation = rrt::Orientation::kGreedyQuantized;
  std::vector<double> times;
  const Bounds& ws = s.workspace;
  for (int i = 0; i < plans; ++i) {
    rrt::Explorer explorer(settings, services);
    PlanRequest request;
    request.current.position = Vec3(ws.min[0] + ws.size()[0] * (0.05 + 0.1 * (i % 10)),
                                    ws.min[1] + ws.size()[1] * (i % 2 ? 0.3 : 0.7),
                                    ws.min[2] + ws.size()[2] * 0.5);
    const auto t0 = std::chrono::steady_clock::now();
    const PlanResult r = explorer.plan(request);
    times.push_back(
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
    benchmark::DoNotOptimize(r.gain);
  }
  std::sort(times.begin(), times.end());
  return times[times.size() / 2];
}

void BM_plan_grid(benchmark::State& state) {
  Setup& s = setup();
  GridViewGain view(*s.map, s.rig, s.semantic, s.workspace, kGainRange);
  std::uint64_t seed = 1;
  for (auto _ : state) benchmark::DoNotOptimize(planMs(view, seed++, 1));
}
BENCHMARK(BM_plan_grid)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace nbv

int main(int argc, char** argv) {
  nbv::bench_args::Args args = nbv::bench_args::parse(argc, argv, "--benchmark_min_time=0.2");
  const bool quick = args.quick;
  int n = args.argc();
  nbv::prepare(quick);
  benchmark::Initialize(&n, args.argv.data());
  benchmark::RunSpecifiedBenchmarks();
  nbv::Setup& s = nbv::setup();
  const int plans = quick ? 10 : 40;
  nbv::GridViewGain grid(*s.map, s.rig, s.semantic, s.workspace, nbv::kGainRange);
  nbv::ReferenceViewGain reference(*s.map, s.rig, s.semantic, s.workspace, nbv::kGainRange);
  const double t_grid = nbv::planMs(grid, 1, plans);
  const double t_ref = nbv::planMs(reference, 1, quick ? 3 : 10);
  std::printf("rrt_nbv plan, %s, >= 30 nodes x 8 yaws: median %.2f ms (grid), %.2f ms (reference)\n",
              s.scene_path.c_str(), t_grid, t_ref);
  std::printf("ratio plan_grid_vs_reference %.2f\n", t_ref / t_grid);
  return 0;
}
