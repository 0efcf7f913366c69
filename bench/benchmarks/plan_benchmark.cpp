// rrt_nbv planning time per iteration on a partly mapped map of a real scene (the map of
// gain_benchmark, see benchmark_map.h), M3, the shipyard run's planner settings (gain range 15 m,
// extension range 3 m, UAV radius 0.6 m), a tree of at least 30 nodes, greedy_quantized
// orientation over 8 yaws, semantic gain with vessel_bias, the grid evaluator. Each plan starts
// from one of the scan poses with a fresh planner, the first after a map change (the evaluator's
// and the collision checker's caches start empty). Prints the median plan time (CPU time of this
// thread) with its breakdown (view gain, map collision checks, the rest: sampling and tree), the
// same at gain range 8 m, the same for the grid with exact rays in between (GridVisibility::rays(),
// plans taking turns with the default's), and
//   ratio plan_grid_vs_grid_rays <grid-with-rays plan time / grid plan time> (and _8m),
//   ratio plan_grid_vs_reference <reference-evaluator plan time / grid plan time>.
// `--quick` (or NBV_BENCH_QUICK=1) plans fewer times; `--no-reference` skips the reference plans
// (for profiling the grid evaluator).
#include <benchmark/benchmark.h>

#include <algorithm>
#include <cstdio>
#include <ctime>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "../../plugins/planners/rrt_nbv/rrt_explorer.h"
#include "bench_timing.h"
#include "benchmark_map.h"
#include "map/grid_view_gain.h"
#include "map/map_collision.h"
#include "map/reference_view_gain.h"

namespace nbv {
namespace {

using namespace bench_map;  // NOLINT: the shared map fixture

constexpr double kRunGainRange = 15.0;  // scenes/shipyard/run.yaml
constexpr double kRunExtension = 3.0;

using bench_timing::threadCpuSeconds;

// Services that time the calls they pass on.
struct TimedViewGain : ViewGain {
  const ViewGain& inner;
  mutable double seconds = 0.0;
  mutable int calls = 0;
  mutable GridViewGainStats work{};  // summed over the calls (grid evaluator only)
  explicit TimedViewGain(const ViewGain& v) : inner(v) {}
  void evaluate(const Vec3& p, std::span<const double> yaws, std::span<double> gains,
                const ViewGainOptions& o) const override {
    const double t0 = threadCpuSeconds();
    inner.evaluate(p, yaws, gains, o);
    seconds += threadCpuSeconds() - t0;
    ++calls;
    if (dynamic_cast<const GridViewGain*>(&inner)) {
      work += GridViewGain::lastStats();
    }
  }
};
struct TimedCollision : CollisionChecker {
  const CollisionChecker& inner;
  mutable double seconds = 0.0;
  explicit TimedCollision(const CollisionChecker& c) : inner(c) {}
  bool pointFree(const Vec3& p, const CollisionOptions& o) const override {
    const double t0 = threadCpuSeconds();
    const bool free = inner.pointFree(p, o);
    seconds += threadCpuSeconds() - t0;
    return free;
  }
  bool segmentFree(const Vec3& a, const Vec3& b, const CollisionOptions& o) const override {
    const double t0 = threadCpuSeconds();
    const bool free = inner.segmentFree(a, b, o);
    seconds += threadCpuSeconds() - t0;
    return free;
  }
};

struct PlanTimes {
  double total = 0, gain = 0, collision = 0, nodes = 0, gain_calls = 0;  // medians (ms, counts)
  GridViewGainStats work{};  // per gain call, over all plans
};

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.empty() ? 0.0 : v[v.size() / 2];
}

rrt::Settings runSettings(double gain_range) {
  rrt::Settings settings;
  settings.initial_iterations = 30;
  settings.gain_range = gain_range;
  settings.extension_range = kRunExtension;
  settings.uav_radius = 0.6;
  settings.orientation = rrt::Orientation::kGreedyQuantized;
  return settings;
}

Vec3 startPosition(int i) {
  const Bounds& ws = setup().workspace;
  return Vec3(ws.min[0] + ws.size()[0] * (0.05 + 0.1 * (i % 10)),
              ws.min[1] + ws.size()[1] * (i % 2 ? 0.3 : 0.7), ws.min[2] + ws.size()[2] * 0.5);
}

struct PlanSamples {
  std::vector<double> total, gain, coll, nodes, calls;
  GridViewGainStats work{};
  std::size_t all_calls = 0;

  PlanTimes times() const {
    const std::size_t c = std::max<std::size_t>(1, all_calls);
    const GridViewGainStats w = {work.cells / c,   work.in_view / c, work.rays / c,
                                 work.visible / c, work.valued / c,  work.bricks_filled / c,
                                 work.pass / c,    work.shares / c};
    return {median(total), median(gain), median(coll), median(nodes), median(calls), w};
  }
};

using MakeView = std::function<std::unique_ptr<ViewGain>(double)>;

// Plans `plans` times with each evaluator, the evaluators taking turns plan by plan (so a busy
// machine slows them alike), each plan with a fresh explorer (seed 1, 2, ...), a fresh evaluator
// and a fresh collision checker (their caches start empty, as after a map change).
std::vector<PlanTimes> planTimes(const std::vector<MakeView>& make_views, double gain_range,
                                 int plans) {
  Setup& s = setup();
  std::vector<PlanSamples> samples(make_views.size());
  for (int i = 0; i < plans; ++i)
    for (std::size_t v = 0; v < make_views.size(); ++v) {
      PlanSamples& out = samples[v];
      const std::unique_ptr<ViewGain> view = make_views[v](gain_range);
      const MapCollisionChecker collision(*s.map);
      TimedViewGain timed_view(*view);
      TimedCollision timed_collision(collision);
      Services services;
      services.collision = &timed_collision;
      services.view_gain = &timed_view;
      services.workspace = s.workspace;
      services.seed = std::uint64_t(i + 1);
      rrt::Explorer explorer(runSettings(gain_range), services);
      PlanRequest request;
      request.current.position = startPosition(i);
      const double t0 = threadCpuSeconds();
      const PlanResult r = explorer.plan(request);
      out.total.push_back(1e3 * (threadCpuSeconds() - t0));
      out.gain.push_back(1e3 * timed_view.seconds);
      out.coll.push_back(1e3 * timed_collision.seconds);
      out.nodes.push_back(double(explorer.tree().size() - 1));
      out.calls.push_back(timed_view.calls);
      out.all_calls += std::size_t(timed_view.calls);
      out.work += timed_view.work;
      benchmark::DoNotOptimize(r.gain);
    }
  std::vector<PlanTimes> out;
  for (const PlanSamples& p : samples) out.push_back(p.times());
  return out;
}

// The grid evaluator with `visibility` (default: the planner's, soft weights).
MakeView gridView(GridVisibility visibility = {}) {
  return [visibility](double range) -> std::unique_ptr<ViewGain> {
    Setup& s = setup();
    return std::make_unique<GridViewGain>(*s.map, s.rig, s.semantic, s.workspace, range,
                                          visibility);
  };
}
MakeView referenceView() {
  return [](double range) -> std::unique_ptr<ViewGain> {
    Setup& s = setup();
    return std::make_unique<ReferenceViewGain>(*s.map, s.rig, s.semantic, s.workspace, range);
  };
}

void BM_plan_grid(benchmark::State& state) {
  for (auto _ : state) benchmark::DoNotOptimize(planTimes({gridView()}, kRunGainRange, 1)[0].total);
}
BENCHMARK(BM_plan_grid)->Unit(benchmark::kMillisecond);

void print(const char* what, double range, const PlanTimes& t) {
  std::printf(
      "rrt_nbv plan, %s, gain range %.0f m: median %.2f ms (view gain %.2f ms in %.0f calls, "
      "collision %.2f ms, sampling and tree %.2f ms), %.0f nodes\n",
      what, range, t.total, t.gain, t.gain_calls, t.collision,
      std::max(0.0, t.total - t.gain - t.collision), t.nodes);
  if (t.work.cells)
    std::printf(
        "  per gain call: %zu voxels in range, %zu in view, %zu exact rays, %zu counted, %zu "
        "newly valued, %zu bricks read; visibility pass %zu voxels, %zu with a share of free "
        "paths\n",
        t.work.cells, t.work.in_view, t.work.rays, t.work.visible, t.work.valued,
        t.work.bricks_filled, t.work.pass, t.work.shares);
}

}  // namespace
}  // namespace nbv

int main(int argc, char** argv) {
  nbv::bench_args::Args args = nbv::bench_args::parse(argc, argv, "--benchmark_min_time=0.2");
  const bool quick = args.quick;
  const bool with_reference = !nbv::bench_args::takeFlag(args, "--no-reference");
  int n = args.argc();
  nbv::bench_map::prepare(quick);
  benchmark::Initialize(&n, args.argv.data());
  benchmark::RunSpecifiedBenchmarks();
  const nbv::bench_map::Setup& s = nbv::bench_map::setup();
  const int plans = quick ? 10 : 40;
  std::printf("scene %s, M3, >= 30 nodes x 8 yaws (greedy_quantized), extension 3 m, CPU time\n",
              s.scene_path.c_str());
  // The planner's evaluator and, taking turns with it, the grid with exact rays in between
  // (GridVisibility::rays(), the default before soft weights).
  const std::vector<nbv::MakeView> grids = {nbv::gridView(),
                                            nbv::gridView(nbv::GridVisibility::rays())};
  const std::vector<nbv::PlanTimes> grid = nbv::planTimes(grids, nbv::kRunGainRange, plans);
  nbv::print("grid", nbv::kRunGainRange, grid[0]);
  nbv::print("grid with exact rays", nbv::kRunGainRange, grid[1]);
  const std::vector<nbv::PlanTimes> grid8 = nbv::planTimes(grids, 8.0, plans);
  nbv::print("grid", 8.0, grid8[0]);
  nbv::print("grid with exact rays", 8.0, grid8[1]);
  std::printf("ratio plan_grid_vs_grid_rays %.2f\n", grid[1].total / grid[0].total);
  std::printf("ratio plan_grid_vs_grid_rays_8m %.2f\n", grid8[1].total / grid8[0].total);
  if (!with_reference) return 0;
  const nbv::PlanTimes ref =
      nbv::planTimes({nbv::referenceView()}, nbv::kRunGainRange, quick ? 3 : 5)[0];
  nbv::print("reference", nbv::kRunGainRange, ref);
  std::printf("ratio plan_grid_vs_reference %.2f\n", ref.total / grid[0].total);
  return 0;
}
