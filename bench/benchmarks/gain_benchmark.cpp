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

namespace nbv {
namespace {

constexpr double kResolution = 0.4;
constexpr double kGainRange = 8.0;
constexpr int kYaws = 8;

std::string scenePath() {
  if (const char* env = std::getenv("NBV_BENCH_SCENE")) return env;
  for (const char* rel : {"scenes/shipyard/scene.yaml", "scenes/ci_dock/scene.yaml"})
    for (const char* root : {".", "..", "../.."}) {
      const std::filesystem::path p = std::filesystem::path(root) / rel;
      if (std::filesystem::exists(p)) return p.string();
    }
  throw std::runtime_error(
      "no scene found: set NBV_BENCH_SCENE to a scene.yaml, or run from the repository root");
}

struct Setup {
  std::string scene_path;
  Bounds workspace;
  Rig rig;
  std::unique_ptr<SemanticMap> map;
  std::vector<Vec3> positions;
  std::vector<double> yaws;
  BircherGain bircher;
  SemanticGain semantic;
  bool quick = false;
};

Setup& setup() {
  static Setup s;
  return s;
}

void prepare(bool quick) {
  Setup& s = setup();
  s.quick = quick;
  s.scene_path = scenePath();
  World world(s.scene_path, kResolution);
  s.workspace = world.scene().workspace;
  s.rig = rigPreset("M3");
  MapConfig config;
  config.resolution = kResolution;
  config.classes = world.scene().classes;
  s.map = std::make_unique<SemanticMap>(config);
  const int k_n = config.classes.size();
  InverseModel model;
  model.name = "hornung";
  const float hit = float(logOdds(0.7));
  const Bounds& ws = s.workspace;
  // A short "flight" along the workspace's long axis: the map ends up partly explored.
  std::vector<Frame> frames;
  for (int i = 0; i < 10; ++i) {
    Pose pose;
    pose.position =
        Vec3(ws.min[0] + ws.size()[0] * (0.05 + 0.1 * i),
             ws.min[1] + ws.size()[1] * (i % 2 ? 0.3 : 0.7), ws.min[2] + ws.size()[2] * 0.5);
    pose.yaw = 1.3 * i;
    world.renderer().renderRig(s.rig, pose, frames);
    for (std::size_t c = 0; c < frames.size(); ++c) {
      const Frame& f = frames[c];
      const CameraIntrinsics& k = s.rig.cameras[c].intrinsics;
      std::vector<Eigen::Vector3f> points;
      std::vector<float> probs;
      for (int y = 0; y < f.height; ++y)
        for (int x = 0; x < f.width; ++x) {
          const std::size_t idx = std::size_t(y) * f.width + x;
          const float d = f.depth[idx];
          if (!(d > 0.0f)) continue;
          points.push_back((f.world_T_camera * (pixelRay(k, x, y) * double(d))).cast<float>());
          const int label = f.labels.empty() ? 0 : int(f.labels[idx]) % k_n;
          for (int q = 0; q < k_n; ++q) probs.push_back(q == label ? 0.9f : 0.1f / (k_n - 1));
        }
      const std::vector<float> hits(points.size(), hit);
      ScanInput scan;
      scan.origin = f.world_T_camera.translation();
      scan.endpoints = points;
      scan.hit_log_odds = hits;
      scan.class_probs = probs;
      scan.max_range = k.max_range;
      s.map->insertScan(scan, model);
    }
  }
  Rng rng(7);
  // Poses near what was mapped (within the gain range of a scan pose), so occlusion matters.
  while (s.positions.size() < 200) {
    const Vec3 p(rng.uniform(ws.min[0], ws.max[0]), rng.uniform(ws.min[1], ws.max[1]),
                 rng.uniform(ws.min[2] + 0.5, ws.max[2] - 0.5));
    if (s.map->state(s.map->coder().key(p)).occupancy == Occupancy::kOccupied) continue;
    s.positions.push_back(p);
  }
  for (int i = 0; i < kYaws; ++i)
    s.yaws.push_back(-std::numbers::pi + 2 * std::numbers::pi * i / kYaws);
  s.bircher.configure(Params("gain"), Services{});
  Params p("gain");
  p.set("preset", "vessel_bias");
  Services services;
  services.classes = &config.classes;
  s.semantic.configure(p, services);
}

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
  bool quick = std::getenv("NBV_BENCH_QUICK") != nullptr;
  std::vector<char*> args;
  for (int i = 0; i < argc; ++i) {
    if (std::strcmp(argv[i], "--quick") == 0) {
      quick = true;
      continue;
    }
    args.push_back(argv[i]);
  }
  static char min_time[] = "--benchmark_min_time=0.2";
  if (quick) args.push_back(min_time);
  int n = int(args.size());
  nbv::prepare(quick);
  benchmark::Initialize(&n, args.data());
  benchmark::RunSpecifiedBenchmarks();
  nbv::report();
  return 0;
}
