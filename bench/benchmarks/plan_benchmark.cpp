// rrt_nbv planning time per iteration on a partly mapped map of a real scene (the map of
// gain_benchmark), M3, gain range 8 m, a tree of at least 30 nodes, greedy_quantized orientation
// over 8 yaws, the grid evaluator, semantic gain with vessel_bias. Prints the median plan time and
//   ratio plan_grid_vs_reference <reference-evaluator plan time / grid plan time>.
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
#include "../../plugins/planners/rrt_nbv/rrt_explorer.h"
#include "map/grid_view_gain.h"
#include "map/map_collision.h"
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
