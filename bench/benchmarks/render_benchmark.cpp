// Render speed against Embree's plain single-ray API, on the same rays.
//
// Scene: NBV_BENCH_SCENE, else scenes/shipyard/scene.yaml, else scenes/ci_dock/scene.yaml. Rig M3
// (three 512 x 288 cameras) at a few poses inside the workspace with varied headings. Variants:
//   rtcIntersect1_single  baseline: one thread, one rtcIntersect1 per pixel over exactly the rays
//                         the renderer traces (worldRayDirection), writing depth + label
//   render_depth_labels   Renderer::renderRig, depth + labels (8 x 8 tiles, rtcIntersect16, TBB)
//   render_rgb_shadows    the same with RGB: texture, sun + ambient, one shadow ray per lit pixel
//                         (rtcOccluded16), style A
// Counters give Mrays/s (primary rays; the shadow rays of the RGB variant are extra work, not
// counted). At the end it checks that baseline and renderer give the same depths and labels to
// the bit (mismatches are counted and the first few printed), then prints
//   ratio render_vs_rtcIntersect1 <x>, ratio render_rgb_shadows_vs_rtcIntersect1 <x>
// as baseline time / our time from the fastest iteration of each (the machine is shared; the
// minimum is the least disturbed figure). `--quick` (or NBV_BENCH_QUICK=1) runs for well under a
// minute.
#include <benchmark/benchmark.h>
#include <time.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
#include <map>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "bench_args.h"
#include "bench_timing.h"
#include "render/renderer.h"
#include "render/rig.h"
#include "scene/embree_scene.h"
#include "scene/scene.h"

namespace nbv {
namespace {

struct Setup {
  std::string scene_path;
  SceneDescription scene;
  std::unique_ptr<EmbreeScene> embree;
  std::unique_ptr<Renderer> renderer;
  Rig rig;
  std::vector<Pose> poses;
  std::size_t rays = 0;  // per pass over all poses and cameras
  RenderOptions depth_labels{true, true, false, {}};
  RenderOptions rgb{true, true, true, {}};
};

Setup& setup() {
  static Setup s;
  return s;
}

using bench_timing::processCpuSeconds;

// Best wall time, and best process CPU time (all threads), per variant.
bench_timing::BestTimes& bestWall() {
  static bench_timing::BestTimes t;
  return t;
}
bench_timing::BestTimes& bestCpu() {
  static bench_timing::BestTimes t;
  return t;
}

void prepare() {
  Setup& s = setup();
  s.scene_path = bench_args::scenePath();
  s.scene = loadScene(s.scene_path);
  s.embree = std::make_unique<EmbreeScene>(s.scene);
  s.renderer = std::make_unique<Renderer>(*s.embree, s.scene);
  s.rig = rigPreset("M3");
  s.rgb.appearance = Appearance::make(RgbStyle::kA, 1);
  const Bounds& b = s.scene.workspace;
  const Vec3 lo = b.min, span = b.max - b.min;
  // Along the dock at mid height, beside the vessel and above it, looking along and across.
  const double fx[] = {0.08, 0.35, 0.6, 0.85}, fy[] = {0.5, 0.15, 0.85, 0.5};
  const double fz[] = {0.5, 0.4, 0.6, 0.9}, yaw_deg[] = {0.0, 30.0, -120.0, 180.0};
  for (int i = 0; i < 4; ++i)
    s.poses.push_back(Pose{lo + Vec3(fx[i] * span.x(), fy[i] * span.y(), fz[i] * span.z()),
                           yaw_deg[i] * M_PI / 180.0});
  for (const Camera& c : s.rig.cameras)
    s.rays += std::size_t(c.intrinsics.width) * c.intrinsics.height * s.poses.size();
}

// The baseline: a plain loop over the renderer's rays, one rtcIntersect1 each, on one thread.
void traceSingle(const Setup& s, std::vector<Frame>& frames) {
  frames.resize(s.poses.size() * s.rig.cameras.size());
  const RTCScene scene = s.embree->handle();
  const std::uint8_t miss = s.scene.classes.sky >= 0 ? std::uint8_t(s.scene.classes.sky) : kNoLabel;
  RTCIntersectContext context;
  rtcInitIntersectContext(&context);
  std::size_t f = 0;
  for (const Pose& pose : s.poses)
    for (const Camera& cam : s.rig.cameras) {
      const CameraIntrinsics& k = cam.intrinsics;
      Frame& out = frames[f++];
      out.width = k.width;
      out.height = k.height;
      out.world_T_camera = pose.transform() * cam.body_T_camera;
      out.depth.assign(std::size_t(k.width) * k.height, 0.0f);
      out.labels.assign(std::size_t(k.width) * k.height, kNoLabel);
      const Eigen::Matrix3f rot = out.world_T_camera.linear().cast<float>();
      const Eigen::Vector3f o = out.world_T_camera.translation().cast<float>();
      const float min_range = float(k.min_range), max_range = float(k.max_range);
      for (int y = 0; y < k.height; ++y)
        for (int x = 0; x < k.width; ++x) {
          const Eigen::Vector3f d = worldRayDirection(rot, k, x, y);
          RTCRayHit rh;
          rh.ray.org_x = o.x();
          rh.ray.org_y = o.y();
          rh.ray.org_z = o.z();
          rh.ray.dir_x = d.x();
          rh.ray.dir_y = d.y();
          rh.ray.dir_z = d.z();
          rh.ray.tnear = 0.0f;
          rh.ray.tfar = std::numeric_limits<float>::infinity();
          rh.ray.time = 0.0f;
          rh.ray.mask = ~0u;
          rh.ray.id = 0;
          rh.ray.flags = 0;
          rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
          rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
          rtcIntersect1(scene, &context, &rh);
          const std::size_t p = std::size_t(y) * k.width + x;
          if (rh.hit.geomID == RTC_INVALID_GEOMETRY_ID) {
            out.labels[p] = miss;
            continue;
          }
          if (rh.ray.tfar >= min_range && rh.ray.tfar <= max_range) out.depth[p] = rh.ray.tfar;
          out.labels[p] = std::uint8_t(s.embree->classOf(rh.hit.geomID));
        }
    }
}

void traceOurs(const Setup& s, const RenderOptions& options, std::vector<Frame>& frames) {
  frames.resize(s.poses.size() * s.rig.cameras.size());
  std::vector<Frame> rig_frames;
  std::size_t f = 0;
  for (const Pose& pose : s.poses) {
    s.renderer->renderRig(s.rig, pose, rig_frames, options);
    for (Frame& fr : rig_frames) std::swap(frames[f++], fr);
  }
}

template <typename Fn>
void timed(benchmark::State& state, const char* name, Fn&& fn) {
  for (auto _ : state) {
    const double c0 = processCpuSeconds();
    const auto t0 = std::chrono::steady_clock::now();
    fn();
    const auto t1 = std::chrono::steady_clock::now();
    bestWall().record(name, std::chrono::duration<double>(t1 - t0).count());
    bestCpu().record(name, processCpuSeconds() - c0);
  }
  state.counters["Mrays/s"] =
      benchmark::Counter(double(setup().rays) / 1e6, benchmark::Counter::kIsIterationInvariantRate);
}

void BM_Baseline(benchmark::State& state) {
  std::vector<Frame> frames;
  timed(state, "rtcIntersect1_single", [&] {
    traceSingle(setup(), frames);
    benchmark::DoNotOptimize(frames.data());
  });
}

void BM_DepthLabels(benchmark::State& state) {
  std::vector<Frame> frames;
  timed(state, "render_depth_labels", [&] {
    traceOurs(setup(), setup().depth_labels, frames);
    benchmark::DoNotOptimize(frames.data());
  });
}

void BM_RgbShadows(benchmark::State& state) {
  std::vector<Frame> frames;
  timed(state, "render_rgb_shadows", [&] {
    traceOurs(setup(), setup().rgb, frames);
    benchmark::DoNotOptimize(frames.data());
  });
}

// Bitwise comparison of depths and labels; prints the first few differences.
std::size_t compare(const char* what, const std::vector<Frame>& base,
                    const std::vector<Frame>& ours) {
  std::size_t mismatches = 0;
  for (std::size_t f = 0; f < base.size(); ++f)
    for (std::size_t p = 0; p < base[f].depth.size(); ++p) {
      const bool depth_same = std::memcmp(&base[f].depth[p], &ours[f].depth[p], sizeof(float)) == 0;
      if (depth_same && base[f].labels[p] == ours[f].labels[p]) continue;
      if (++mismatches <= 5)
        std::printf(
            "  %s mismatch frame %zu pixel (%zu, %zu): depth %.9g vs %.9g, label %d vs %d\n", what,
            f, p % base[f].width, p / base[f].width, base[f].depth[p], ours[f].depth[p],
            base[f].labels[p], ours[f].labels[p]);
    }
  return mismatches;
}

void report() {
  const Setup& s = setup();
  const auto get = [](const char* n) { return bestWall().get(n); };
  const auto cpu = [](const char* n) { return bestCpu().get(n); };
  std::printf("\nscene %s: %zu triangles; M3 rig, %zu poses, %zu primary rays per pass\n",
              s.scene_path.c_str(), s.scene.triangleCount(), s.poses.size(), s.rays);
  for (const char* n : {"rtcIntersect1_single", "render_depth_labels", "render_rgb_shadows"})
    std::printf("%-22s best %8.2f ms/pass %8.2f Mrays/s  cpu %8.2f ms/pass (all threads)\n", n,
                1e3 * get(n), double(s.rays) / get(n) / 1e6, 1e3 * cpu(n));

  std::vector<Frame> base, ours, rgb;
  traceSingle(s, base);
  traceOurs(s, s.depth_labels, ours);
  traceOurs(s, s.rgb, rgb);
  const std::size_t m1 = compare("depth_labels", base, ours);
  const std::size_t m2 = compare("rgb_shadows", base, rgb);
  std::printf("parity depth+labels vs rtcIntersect1: %zu of %zu pixels differ\n", m1, s.rays);
  std::printf("parity rgb pass depth+labels vs rtcIntersect1: %zu of %zu pixels differ\n", m2,
              s.rays);
  // What the ratios would be with every core to ourselves: CPU work spread over the cores.
  const double cores = double(std::max(1u, std::thread::hardware_concurrency()));
  std::printf("estimate on %.0f idle cores: depth+labels %.2fx, rgb+shadows %.2fx\n", cores,
              cpu("rtcIntersect1_single") / (cpu("render_depth_labels") / cores),
              cpu("rtcIntersect1_single") / (cpu("render_rgb_shadows") / cores));
  std::printf("ratio render_vs_rtcIntersect1 %.2f\n",
              get("rtcIntersect1_single") / get("render_depth_labels"));
  std::printf("ratio render_rgb_shadows_vs_rtcIntersect1 %.2f\n",
              get("rtcIntersect1_single") / get("render_rgb_shadows"));
}

}  // namespace
}  // namespace nbv

int main(int argc, char** argv) {
  nbv::bench_args::Args args = nbv::bench_args::parse(argc, argv, "--benchmark_min_time=0.3");
  int n = args.argc();
  try {
    nbv::prepare();
  } catch (const std::exception& e) {
    std::fprintf(stderr, "render_benchmark: %s\n", e.what());
    return 2;
  }
  const int repetitions = args.quick ? 2 : 5;
  // Interleaved repetitions: the three variants share whatever load the machine has.
  for (int r = 0; r < repetitions; ++r) {
    benchmark::RegisterBenchmark("rtcIntersect1_single", nbv::BM_Baseline)
        ->Unit(benchmark::kMillisecond)
        ->UseRealTime();
    benchmark::RegisterBenchmark("render_depth_labels", nbv::BM_DepthLabels)
        ->Unit(benchmark::kMillisecond)
        ->UseRealTime();
    benchmark::RegisterBenchmark("render_rgb_shadows", nbv::BM_RgbShadows)
        ->Unit(benchmark::kMillisecond)
        ->UseRealTime();
  }
  benchmark::Initialize(&n, args.argv.data());
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  nbv::report();
  return 0;
}
