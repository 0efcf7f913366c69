// Map fusion speed and parity against OctoMap, on real rendered scans.
//
// Scans: the scene of NBV_BENCH_SCENE, else scenes/shipyard/scene.yaml, else
// scenes/ci_dock/scene.yaml; rig M3 (512 x 288 per camera), ideal depth, poses on a grid inside
// the workspace at mid height with varied headings. Every variant inserts the same points with the
// same origin and max range (the camera's) into a fresh map per iteration:
//   octomap_exact        octomap::OcTree::insertPointCloud (discretize = false)
//   octomap_discretized  the same with discretize = true (endpoint de-duplication; not exact)
//   ours_hornung         SemanticMap::insertScan, OctoMap's model (exact: same keys and log-odds),
//                        voxels decided in the camera's image into a bit grid, in parallel (the
//                        default path, projective_traversal.h)
//   ours_hornung_bundles the same with rays traced in bundles (bundle_traversal.h)
//   ours_hornung_rays    the same with one traversal per ray
//   ours_hornung_serial  the serial reference path (parallel_fusion = false)
//   ours_gaussian_k5     the axial Gaussian model (eqs. 6-7) with K = 5 class fusion
//   ours_hornung_fast    ours_hornung with the free-space approximation of fusion.free_stride =
//                        2 (only every 2nd pixel in x and y carves free space; every point still
//                        marks its end voxel), with its own parity line; ours_hornung_fast4 the
//                        same with free_stride = 4, whose 8.7k rays per scan the default
//                        traversal (kAuto) walks one by one; ours_hornung_fast4_boxes forces the
//                        box pass on them instead (the same map), to show the choice
// At the end it prints the parity of ours_hornung with octomap_exact (free / occupied / unknown
// per workspace voxel), points/s, ms per scan, insertScan's phase times (FusionProfile of the best
// iteration), bytes per voxel, memory, and the lines
//   ratio fusion_vs_octomap <x>, ratio fusion_vs_octomap_discretized <x>,
//   ratio fusion_1thread_vs_octomap_discretized <x> (ours on one thread, like OctoMap),
//   parity fusion_vs_octomap <fraction>, and for ours_hornung_fast ratio fusion_fast_vs_octomap,
//   ratio fusion_fast_vs_octomap_discretized, parity fusion_fast_vs_octomap (fast4 likewise).
// Every variant runs three repetitions in random interleaved order (Google Benchmark's
// --benchmark_enable_random_interleaving; pass --benchmark_repetitions to change) and each variant
// reports its best iteration, so a machine whose speed drifts during the run treats baselines and
// ours alike. `--quick` (or NBV_BENCH_QUICK=1) uses fewer poses and iterations (about a minute).
#include <benchmark/benchmark.h>
#include <octomap/OcTree.h>
#include <tbb/global_control.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <limits>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "../../plugins/sensors/pinhole_rgbd/pinhole_rgbd.h"
#include "bench_args.h"
#include "bench_timing.h"
#include "loop/frame_fusion.h"
#include "loop/world.h"
#include "map/log_odds.h"
#include "map/semantic_map.h"
#include "map/voxel_blocks.h"
#include "render/renderer.h"
#include "render/rig.h"

namespace nbv {
namespace {

constexpr double kResolution = 0.4;
constexpr int kClasses = 5;
// fusion.free_stride of the approximate variants: ours_hornung_fast (and _1thread) and
// ours_hornung_fast4.
constexpr int kFreeStrides[] = {2, 4};
constexpr int kSparse = int(std::size(kFreeStrides));

struct Scan {
  Vec3 origin;
  std::vector<Eigen::Vector3f> points;
  std::vector<float> ranges;
  std::vector<float> class_probs;  // points x kClasses
  double max_range = 20.0;
  ScanProjection projection;  // the camera's image
  // Per entry of kFreeStrides: the points of every n-th pixel in x and y (as FrameFusion lists
  // them) and the projection of that sub-image.
  struct Sparse {
    std::vector<std::uint32_t> free_rays;
    ScanProjection projection;
  } sparse[kSparse];
};

struct Setup {
  std::string scene_path;
  Bounds workspace;
  std::vector<Scan> scans;
  std::size_t points = 0;
  int iterations = 3;
};

Setup& setup() {
  static Setup s;
  return s;
}

bench_timing::BestTimes& bestSeconds() {
  static bench_timing::BestTimes t;
  return t;
}

// insertScan's phase times of each variant's best iteration.
std::map<std::string, FusionProfile>& bestProfiles() {
  static std::map<std::string, FusionProfile> m;
  return m;
}

void prepare(bool quick) {
  Setup& s = setup();
  s.scene_path = bench_args::scenePath();
  World world(s.scene_path, kResolution);
  s.workspace = world.scene().workspace;
  const Rig rig = rigPreset("M3");
  const int grid = quick ? 2 : 3;
  const Bounds& ws = s.workspace;
  std::vector<Frame> frames;
  for (int i = 0; i < grid; ++i) {
    for (int j = 0; j < grid; ++j) {
      Pose pose;
      pose.position = Vec3(ws.min[0] + (ws.max[0] - ws.min[0]) * (i + 0.5) / grid,
                           ws.min[1] + (ws.max[1] - ws.min[1]) * (j + 0.5) / grid,
                           0.5 * (ws.min[2] + ws.max[2]));
      pose.yaw = 0.7 * (i * grid + j);
      world.renderer().renderRig(rig, pose, frames);
      for (std::size_t c = 0; c < frames.size(); ++c) {
        const Frame& f = frames[c];
        const CameraIntrinsics& k = rig.cameras[c].intrinsics;
        Scan scan;
        scan.origin = f.world_T_camera.translation();
        scan.max_range = k.max_range;
        scan.projection = cameraProjection(k, f.world_T_camera);
        for (int q = 0; q < kSparse; ++q)
          scan.sparse[q].projection = cameraProjection(k, f.world_T_camera, kFreeStrides[q]);
        for (int y = 0; y < f.height; ++y)
          for (int x = 0; x < f.width; ++x) {
            const std::size_t idx = std::size_t(y) * f.width + x;
            const float d = f.depth[idx];
            if (!(d > 0.0f)) continue;
            for (int q = 0; q < kSparse; ++q)
              if (x % kFreeStrides[q] == 0 && y % kFreeStrides[q] == 0)
                scan.sparse[q].free_rays.push_back(std::uint32_t(scan.points.size()));
            const Vec3 pc = pixelRay(k, x, y) * double(d);
            scan.points.push_back((f.world_T_camera * pc).cast<float>());
            scan.ranges.push_back(float(pc.norm()));
            // An oracle-like segmenter: 0.9 on the rendered label (folded to K classes).
            const int label = f.labels.empty() ? 0 : int(f.labels[idx]) % kClasses;
            for (int q = 0; q < kClasses; ++q)
              scan.class_probs.push_back(q == label ? 0.9f : 0.1f / (kClasses - 1));
          }
        s.points += scan.points.size();
        s.scans.push_back(std::move(scan));
      }
    }
  }
  s.iterations = quick ? 2 : 5;
}

octomap::Pointcloud cloudOf(const Scan& scan) {
  octomap::Pointcloud cloud;
  cloud.reserve(scan.points.size());
  for (const auto& p : scan.points) cloud.push_back(p[0], p[1], p[2]);
  return cloud;
}

InverseModel hornungOf(const octomap::OcTree& tree) {
  InverseModel m;
  m.name = "hornung";
  m.miss_log_odds = tree.getProbMissLog();
  m.clamp_min_log_odds = tree.getClampingThresMinLog();
  m.clamp_max_log_odds = tree.getClampingThresMaxLog();
  return m;
}

using Traversal = MapConfig::Traversal;

MapConfig mapConfig(int classes, bool parallel = true,
                    Traversal traversal = Traversal::kAuto) {
  MapConfig c;
  c.parallel_fusion = parallel;
  c.traversal = traversal;
  c.resolution = kResolution;
  for (int k = 0; k < classes; ++k) c.classes.names.push_back("class" + std::to_string(k));
  return c;
}

using Clock = std::chrono::steady_clock;

void record(const std::string& name, Clock::time_point t0, const FusionProfile* profile = nullptr) {
  const double s = std::chrono::duration<double>(Clock::now() - t0).count();
  if (bestSeconds().record(name, s) && profile) bestProfiles()[name] = *profile;
}

void insertOctomap(octomap::OcTree& tree, const std::vector<octomap::Pointcloud>& clouds,
                   bool discretize) {
  const Setup& s = setup();
  for (std::size_t i = 0; i < s.scans.size(); ++i) {
    const Vec3& o = s.scans[i].origin;
    tree.insertPointCloud(clouds[i], octomap::point3d(float(o[0]), float(o[1]), float(o[2])),
                          s.scans[i].max_range, false, discretize);
  }
}

void BM_Octomap(benchmark::State& state, bool discretize) {
  const Setup& s = setup();
  std::vector<octomap::Pointcloud> clouds;
  for (const Scan& scan : s.scans) clouds.push_back(cloudOf(scan));
  for (auto _ : state) {
    const auto t0 = Clock::now();
    octomap::OcTree tree(kResolution);
    insertOctomap(tree, clouds, discretize);
    benchmark::DoNotOptimize(tree.size());
    record(discretize ? "octomap_discretized" : "octomap_exact", t0);
  }
  state.counters["points_per_s"] =
      benchmark::Counter(double(s.points), benchmark::Counter::kIsIterationInvariantRate);
}

void insertOurs(SemanticMap& map, const InverseModel& model, const SensorModel* gaussian,
                int sparse = -1) {  // an index of kFreeStrides, or -1: every ray carves
  std::vector<float> hits;
  for (const Scan& scan : setup().scans) {
    hits.resize(scan.points.size());
    if (gaussian)
      gaussian->hitLogOdds(scan.ranges, hits);
    else
      std::fill(hits.begin(), hits.end(), float(logOdds(0.7)));
    ScanInput in;
    in.origin = scan.origin;
    in.endpoints = scan.points;
    in.hit_log_odds = hits;
    if (gaussian) in.class_probs = scan.class_probs;
    in.max_range = scan.max_range;
    in.projection = sparse >= 0 ? &scan.sparse[sparse].projection : &scan.projection;
    if (sparse >= 0) in.free_rays = scan.sparse[sparse].free_rays;
    map.insertScan(in, model);
  }
}

std::unique_ptr<SensorModel> gaussianSensor() {
  Params params("sensor");
  params.set("inverse_model", "axial_gaussian");
  Services services;
  services.map_resolution = kResolution;
  auto sensor = std::make_unique<PinholeRgbd>();
  sensor->configure(params, services);
  return sensor;
}

void BM_Ours(benchmark::State& state, const char* name, bool gaussian, bool parallel,
             Traversal traversal, int threads, int sparse) {
  const Setup& s = setup();
  std::unique_ptr<tbb::global_control> limit;
  if (threads > 0)
    limit = std::make_unique<tbb::global_control>(tbb::global_control::max_allowed_parallelism,
                                                  std::size_t(threads));
  const octomap::OcTree reference(kResolution);
  const auto sensor = gaussian ? gaussianSensor() : nullptr;
  const InverseModel model = gaussian ? sensor->inverseModel() : hornungOf(reference);
  for (auto _ : state) {
    const auto t0 = Clock::now();
    SemanticMap map(mapConfig(gaussian ? kClasses : 0, parallel, traversal));
    insertOurs(map, model, sensor.get(), sparse);
    benchmark::DoNotOptimize(map.observedCount());
    record(name, t0, &map.fusionProfile());
  }
  state.counters["points_per_s"] =
      benchmark::Counter(double(s.points), benchmark::Counter::kIsIterationInvariantRate);
}

// Three-state class of a log-odds value, the same rule for both maps (semantic_map.cpp).
Occupancy classify(bool known, float l, float occupied, float free) {
  if (!known) return Occupancy::kUnknown;
  return l >= occupied ? Occupancy::kOccupied : l <= free ? Occupancy::kFree : Occupancy::kUnknown;
}

struct Parity {
  std::size_t voxels = 0, agree = 0, known = 0, known_agree = 0;
};

Parity parity(const SemanticMap& map, const octomap::OcTree& tree) {
  const float occupied = float(logOdds(0.7)), free = 0.0f;
  const KeyCoder& coder = map.coder();
  const Bounds& ws = setup().workspace;
  const VoxelKey lo = coder.key(ws.min), hi = coder.key(ws.max);
  Parity p;
  for (int x = lo.k[0]; x <= hi.k[0]; ++x)
    for (int y = lo.k[1]; y <= hi.k[1]; ++y)
      for (int z = lo.k[2]; z <= hi.k[2]; ++z) {
        VoxelKey key;
        key.k[0] = std::uint16_t(x), key.k[1] = std::uint16_t(y), key.k[2] = std::uint16_t(z);
        if (!ws.contains(coder.centre(key))) continue;
        const VoxelState ours = map.state(key);
        const octomap::OcTreeNode* node =
            tree.search(octomap::OcTreeKey(key.k[0], key.k[1], key.k[2]));
        const Occupancy a = classify(ours.observed, map.occupancyLogOdds(key), occupied, free);
        const Occupancy b =
            classify(node != nullptr, node ? node->getLogOdds() : 0.0f, occupied, free);
        ++p.voxels;
        p.agree += a == b;
        if (ours.observed || node) {
          ++p.known;
          p.known_agree += a == b;
        }
      }
  return p;
}

void report() {
  const Setup& s = setup();
  auto get = [](const char* n) { return bestSeconds().get(n); };
  const double scans = double(s.scans.size());
  std::printf("\nscene %s: %zu scans (M3, 512x288), %zu points, %.0f points/scan\n",
              s.scene_path.c_str(), s.scans.size(), s.points, double(s.points) / scans);
  for (const char* n : {"octomap_exact", "octomap_discretized", "ours_hornung_serial",
                        "ours_hornung_rays", "ours_hornung_bundles", "ours_hornung_1thread",
                        "ours_hornung", "ours_gaussian_k5", "ours_hornung_fast",
                        "ours_hornung_fast_1thread", "ours_hornung_fast4",
                        "ours_hornung_fast4_boxes"})
    std::printf("%-20s %8.2f ms/scan %8.2f Mpoints/s\n", n, 1e3 * get(n) / scans,
                double(s.points) / get(n) / 1e6);
  std::printf("phases, ms/scan: endpoints rays traverse free_update hit_update\n");
  for (const auto& [name, f] : bestProfiles()) {
    const double per = 1.0 / double(std::max<std::size_t>(f.scans, 1)), k = 1e3 * per;
    std::printf("%-20s %8.2f %6.2f %8.2f %11.2f %10.2f\n", name.c_str(), k * f.endpoints,
                k * f.rays, k * f.traverse, k * f.free_update, k * f.hit_update);
    std::printf("%-20s per scan: %.0f returns in %.0f runs ending in one voxel, %.0f end voxels\n",
                "", double(s.points) / scans, per * double(f.endpoint_runs),
                per * double(f.endpoint_voxels));
    if (f.rays_traced == 0) continue;
    std::printf("%-20s per scan: %.0f rays traced (%.0f fragile), %.0f exact ties", "",
                per * double(f.rays_traced), per * double(f.rays_fragile),
                per * double(f.exact_ties));
    if (f.bundles > 0)
      std::printf(", %.0f bundles, %.0f tests", per * double(f.bundles),
                  per * double(f.bundle_tests));
    if (f.boxes > 0)
      std::printf(", %.0f boxes, %.0f voxels and %.0f ray tests by the exact rule, %zu fallbacks",
                  per * double(f.boxes), per * double(f.voxel_tests), per * double(f.ray_tests),
                  f.fallbacks);
    std::printf("\n");
  }

  octomap::OcTree tree(kResolution);
  std::vector<octomap::Pointcloud> clouds;
  for (const Scan& scan : s.scans) clouds.push_back(cloudOf(scan));
  insertOctomap(tree, clouds, false);
  SemanticMap map(mapConfig(0));
  insertOurs(map, hornungOf(tree), nullptr);
  const Parity p = parity(map, tree);
  Parity sparse[kSparse];
  for (int q = 0; q < kSparse; ++q) {
    SemanticMap fast_map(mapConfig(0));
    insertOurs(fast_map, hornungOf(tree), nullptr, q);
    sparse[q] = parity(fast_map, tree);
  }
  SemanticMap semantic(mapConfig(kClasses));
  const auto sensor = gaussianSensor();
  insertOurs(semantic, sensor->inverseModel(), sensor.get());

  std::printf("workspace voxels %zu, agreeing %zu; known to either %zu, agreeing %zu (%.4f)\n",
              p.voxels, p.agree, p.known, p.known_agree, double(p.known_agree) / p.known);
  std::printf("memory ours (K=0) %.1f MB for %zu observed voxels: %.1f B/voxel\n",
              map.memoryBytes() / 1e6, map.observedCount(),
              double(map.memoryBytes()) / map.observedCount());
  std::printf("memory ours (K=5) %.1f MB for %zu observed voxels: %.1f B/voxel\n",
              semantic.memoryBytes() / 1e6, semantic.observedCount(),
              double(semantic.memoryBytes()) / semantic.observedCount());
  std::printf("memory octomap    %.1f MB for %zu nodes: %.1f B/leaf\n", tree.memoryUsage() / 1e6,
              tree.size(), double(tree.memoryUsage()) / tree.getNumLeafNodes());
  // A fully mapped workspace: every 8^3 block overlapping it allocated (sizeof(VoxelBlock), plus K
  // float planes with semantics, plus two hash slots of 12 B at load factor 1/2).
  {
    const KeyCoder& coder = map.coder();
    const VoxelKey lo = coder.key(s.workspace.min), hi = coder.key(s.workspace.max);
    double blocks = 1.0;
    for (int a = 0; a < 3; ++a)
      blocks *= double((hi.k[a] >> kBlockShift) - (lo.k[a] >> kBlockShift) + 1);
    const double voxels = double(p.voxels);
    for (int k : {0, kClasses}) {
      const double bytes =
          blocks * (double(sizeof(VoxelBlock)) + double(k) * kBlockVoxels * sizeof(float) + 24.0);
      std::printf("memory fully mapped workspace (K=%d): %.1f MB for %.0f voxels: %.1f B/voxel\n",
                  k, bytes / 1e6, voxels, bytes / voxels);
    }
  }
  std::printf("cost gaussian_k5 / hornung %.2f\n", get("ours_gaussian_k5") / get("ours_hornung"));
  std::printf("ratio fusion_vs_octomap %.2f\n", get("octomap_exact") / get("ours_hornung"));
  std::printf("ratio fusion_vs_octomap_discretized %.2f\n",
              get("octomap_discretized") / get("ours_hornung"));
  std::printf("ratio fusion_1thread_vs_octomap_discretized %.2f\n",
              get("octomap_discretized") / get("ours_hornung_1thread"));
  std::printf("parity fusion_vs_octomap %.5f\n", double(p.agree) / p.voxels);
  for (int q = 0; q < kSparse; ++q) {
    const Parity& pf = sparse[q];
    const std::string name = q == 0 ? "fast" : "fast" + std::to_string(kFreeStrides[q]);
    const std::string variant = "ours_hornung_" + name;
    std::printf(
        "%s (free_stride %d): workspace voxels agreeing %zu of %zu; known to either %zu, "
        "agreeing %zu (%.4f)\n",
        name.c_str(), kFreeStrides[q], pf.agree, pf.voxels, pf.known, pf.known_agree,
        double(pf.known_agree) / pf.known);
    std::printf("ratio fusion_%s_vs_octomap %.2f\n", name.c_str(),
                get("octomap_exact") / get(variant.c_str()));
    std::printf("ratio fusion_%s_vs_octomap_discretized %.2f\n", name.c_str(),
                get("octomap_discretized") / get(variant.c_str()));
    std::printf("parity fusion_%s_vs_octomap %.5f\n", name.c_str(), double(pf.agree) / pf.voxels);
  }
  std::printf("ratio fusion_fast4_walks_vs_boxes %.2f\n",
              get("ours_hornung_fast4_boxes") / get("ours_hornung_fast4"));
}

}  // namespace
}  // namespace nbv

int main(int argc, char** argv) {
  nbv::bench_args::Args args = nbv::bench_args::parse(argc, argv);
  const bool quick = args.quick;
  int n = args.argc();
  try {
    nbv::prepare(quick);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "fusion_benchmark: %s\n", e.what());
    return 2;
  }
  const int iters = nbv::setup().iterations;
  benchmark::RegisterBenchmark("octomap_exact", nbv::BM_Octomap, false)
      ->Iterations(iters)
      ->Unit(benchmark::kMillisecond);
  benchmark::RegisterBenchmark("octomap_discretized", nbv::BM_Octomap, true)
      ->Iterations(iters)
      ->Unit(benchmark::kMillisecond);
  using nbv::Traversal;
  const struct {
    const char* name;
    bool gaussian, parallel;
    Traversal traversal;
    int threads;  // 0: all
    int sparse;  // index of kFreeStrides, -1: exact
  } variants[] = {{"ours_hornung_serial", false, false, Traversal::kRays, 0, -1},
                  {"ours_hornung_rays", false, true, Traversal::kRays, 0, -1},
                  {"ours_hornung_bundles", false, true, Traversal::kBundles, 0, -1},
                  {"ours_hornung_1thread", false, true, Traversal::kAuto, 1, -1},
                  {"ours_hornung", false, true, Traversal::kAuto, 0, -1},
                  {"ours_gaussian_k5", true, true, Traversal::kAuto, 0, -1},
                  {"ours_hornung_fast", false, true, Traversal::kAuto, 0, 0},
                  {"ours_hornung_fast_1thread", false, true, Traversal::kAuto, 1, 0},
                  {"ours_hornung_fast4", false, true, Traversal::kAuto, 0, 1},
                  {"ours_hornung_fast4_boxes", false, true, Traversal::kProjective, 0, 1}};
  for (const auto& v : variants)
    benchmark::RegisterBenchmark(v.name, nbv::BM_Ours, v.name, v.gaussian, v.parallel, v.traversal,
                                 v.threads, v.sparse)
        ->Iterations(iters)
        ->Unit(benchmark::kMillisecond);
  // Three interleaved repetitions unless the command line asks for other repetitions.
  static char repetitions[] = "--benchmark_repetitions=3";
  static char interleave[] = "--benchmark_enable_random_interleaving=true";
  const bool own = std::any_of(args.argv.begin(), args.argv.end(), [](const char* a) {
    return a && std::strncmp(a, "--benchmark_repetitions", 23) == 0;
  });
  if (!own) {
    args.argv.push_back(repetitions);
    args.argv.push_back(interleave);
    n = args.argc();
  }
  benchmark::Initialize(&n, args.argv.data());
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  nbv::report();
  return 0;
}
