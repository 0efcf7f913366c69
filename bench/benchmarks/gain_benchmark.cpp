// View-gain evaluation: the panorama (fast) evaluator against the reference (nbvplanner-style)
// evaluator on a partly mapped map of a real scene, same poses, same gain functions.
//
// Map: the scene of NBV_BENCH_SCENE, else scenes/shipyard/scene.yaml, else scenes/ci_dock; rig M3
// (512 x 288), scans rendered from 10 poses along the workspace and fused with OctoMap's model and
// oracle-like class probabilities, so the map has free, occupied and unknown space. Poses: 200
// seeded random positions in the workspace that are not occupied, each with 8 quantized yaws.
// Reported: median relative error of the gain per (pose, yaw), the share of poses whose best yaw
// is the same, the time per pose (all 8 yaws) of each evaluator, and
//   ratio gain_vs_reference <reference time / panorama time>.
// `--quick` (or NBV_BENCH_QUICK=1) times fewer reference poses (well under a minute).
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
#include "map/grid_view_gain.h"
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


ViewGainOptions rangeOptions() {
  ViewGainOptions o;
  o.max_range = kGainRange;
  return o;
}

void runEvaluator(benchmark::State& state, const ViewGain& view) {
  Setup& s = setup();
  std::vector<double> gains(s.yaws.size());
  std::size_t i = 0;
  for (auto _ : state) {
    view.evaluate(s.positions[i % s.positions.size()], s.yaws, gains, rangeOptions());
    benchmark::DoNotOptimize(gains.data());
    ++i;
  }
  state.SetLabel("8 yaws per pose");
}

void BM_panorama(benchmark::State& state) {
  Setup& s = setup();
  const GainFunction& g = state.range(0) ? static_cast<const GainFunction&>(s.semantic) : s.bircher;
  PanoramaViewGain view(*s.map, s.rig, g, s.workspace, {0.0, kGainRange});
  runEvaluator(state, view);
}
void BM_reference(benchmark::State& state) {
  Setup& s = setup();
  const GainFunction& g = state.range(0) ? static_cast<const GainFunction&>(s.semantic) : s.bircher;
  ReferenceViewGain view(*s.map, s.rig, g, s.workspace, kGainRange);
  runEvaluator(state, view);
}
void BM_grid(benchmark::State& state) {
  Setup& s = setup();
  const GainFunction& g = state.range(0) ? static_cast<const GainFunction&>(s.semantic) : s.bircher;
  GridViewGain view(*s.map, s.rig, g, s.workspace, kGainRange);
  runEvaluator(state, view);
}
BENCHMARK(BM_grid)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_panorama)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_reference)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);

// Accuracy and the same-run ratio over all poses (reference timed over a subset in quick mode).
void report() {
  Setup& s = setup();
  using Clock = std::chrono::steady_clock;
  for (int which = 0; which < 2; ++which) {
    const GainFunction& g = which ? static_cast<const GainFunction&>(s.semantic) : s.bircher;
    const char* name = which ? "semantic(vessel_bias)" : "bircher";
    GridViewGain fast(*s.map, s.rig, g, s.workspace, kGainRange);
    ReferenceViewGain reference(*s.map, s.rig, g, s.workspace, kGainRange);
    const std::size_t n = s.quick ? 60 : s.positions.size();
    std::vector<double> errors;
    int same_best = 0, poses = 0;
    double t_fast = 0, t_ref = 0;
    std::vector<double> a(s.yaws.size()), b(s.yaws.size());
    for (std::size_t i = 0; i < n; ++i) {
      auto t0 = Clock::now();
      fast.evaluate(s.positions[i], s.yaws, a, rangeOptions());
      auto t1 = Clock::now();
      reference.evaluate(s.positions[i], s.yaws, b, rangeOptions());
      auto t2 = Clock::now();
      t_fast += std::chrono::duration<double>(t1 - t0).count();
      t_ref += std::chrono::duration<double>(t2 - t1).count();
      const double top = *std::max_element(b.begin(), b.end());
      if (!(top > 0.0)) continue;
      ++poses;
      for (std::size_t y = 0; y < b.size(); ++y)
        if (b[y] > 0.0) errors.push_back(std::abs(a[y] - b[y]) / b[y]);
      const auto best = [](const std::vector<double>& v) {
        return std::max_element(v.begin(), v.end()) - v.begin();
      };
      // A tie within 1 % of the reference's best counts as the same choice.
      if (best(a) == best(b) || b[std::size_t(best(a))] >= 0.99 * top) ++same_best;
    }
    std::sort(errors.begin(), errors.end());
    const double median = errors.empty() ? 0.0 : errors[errors.size() / 2];
    const double p90 = errors.empty() ? 0.0 : errors[errors.size() * 9 / 10];
    std::printf("%s: %zu poses x %d yaws, scene %s\n", name, n, kYaws, s.scene_path.c_str());
    std::printf(
        "  median relative gain error %.4f (p90 %.4f), best yaw same in %.1f %% of %d poses\n",
        median, p90, 100.0 * same_best / std::max(1, poses), poses);
    std::printf("  fast (grid) %.3f ms/pose, reference %.3f ms/pose\n", 1e3 * t_fast / n,
                1e3 * t_ref / n);
    if (which == 0)
      std::printf("ratio gain_vs_reference %.2f\n", t_ref / t_fast);
    else
      std::printf("ratio gain_vs_reference_semantic %.2f\n", t_ref / t_fast);
  }
}

}  // namespace
}  // namespace nbv

int main(int argc, char** argv) {
  nbv::bench_args::Args args = nbv::bench_args::parse(argc, argv, "--benchmark_min_time=0.2");
  const bool quick = args.quick;
  int n = args.argc();
  nbv::prepare(quick);
  benchmark::Initialize(&n, args.argv.data());
  benchmark::RunSpecifiedBenchmarks();
  nbv::report();
  return 0;
}
