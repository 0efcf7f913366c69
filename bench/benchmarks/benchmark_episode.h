// One episode of the loop at M3, 512 x 288, as the bench runs it (render depth and labels, the
// sensor's axial noise, the oracle segmenter, fusion of every pixel, rrt_nbv on the map, the first
// edge flown and checked by the Bullet referee), for the benchmarks that time the loop or its
// planning step on the maps of a real episode: iteration_benchmark and plan_benchmark.
// The episode starts at the scene's start pose on an empty map; the planner's evaluator is the grid
// (the bench's default) and, from `switch_at` on, `later` (the reference evaluator for a baseline
// on the same states: the episode is deterministic, so two episodes with the same settings are
// identical up to the switch).
#pragma once

#include <algorithm>
#include <chrono>
#include <memory>
#include <string>
#include <vector>

#include "../../plugins/gains/bircher/bircher_gain.h"
#include "../../plugins/gains/semantic/semantic_gain.h"
#include "../../plugins/planners/rrt_nbv/rrt_explorer.h"
#include "../../plugins/segmenters/oracle/oracle.h"
#include "../../plugins/sensors/pinhole_rgbd/pinhole_rgbd.h"
#include "bench_timing.h"
#include "loop/frame_fusion.h"
#include "loop/world.h"
#include "map/grid_view_gain.h"
#include "map/map_collision.h"
#include "map/reference_view_gain.h"
#include "map/semantic_map.h"
#include "render/renderer.h"
#include "render/rig.h"

namespace nbv::bench_episode {

enum class Evaluator { kGrid, kReference };
enum class Gain { kBircher, kSemanticVesselBias };

// scenes/shipyard/run.yaml's planner: gain range 15 m, extension range 3 m, UAV radius 0.6 m, a
// tree of at least 30 nodes, uniform yaw.
inline rrt::Settings runSettings() {
  rrt::Settings s;
  s.initial_iterations = 30;
  s.gain_range = 15.0;
  s.extension_range = 3.0;
  s.uav_radius = 0.6;
  return s;
}

struct Config {
  int iterations = 12;
  int free_stride = 1;  // fusion.free_stride
  rrt::Settings planner = runSettings();
  Gain gain = Gain::kBircher;
  Evaluator later = Evaluator::kGrid;
  int switch_at = -1;  // iteration from which `later` plans; < 0: never
  int record_from = 0;  // iterations before it are run but not recorded
  // The planner's gain batches over the evaluator's worker threads, as in a run (true), or one
  // viewpoint after the other on the planning thread (false: planning on one core).
  bool threaded_batches = true;
};

struct Phases {
  std::vector<double> render, segment, fuse, plan, act, total;  // wall ms per recorded iteration
  std::vector<double> plan_cpu;  // CPU ms of the planning thread
  std::vector<double> nodes, gain_calls;
  int collisions = 0;  // referee hits over the whole episode, recorded or not
  GridViewGainStats work{};  // grid evaluator counters summed over the recorded iterations
  std::size_t work_calls = 0;  // the gain calls they come from (those run on the planning thread)
};

inline double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.empty() ? 0.0 : v[v.size() / 2];
}

// Passes view-gain calls on to `target` (which may change between calls), counting them, timing
// them (CPU time of the calling thread) and summing the grid evaluator's work counters, which only
// the calls evaluated on this thread have. Batches go one viewpoint after the other through
// evaluate() on this thread (planning on one core) unless `threaded_batches`, when they go whole to
// the target (over its worker threads, as in a run; counted, not timed).
struct MeteredViewGain : ViewGain {
  const ViewGain* target = nullptr;
  bool threaded_batches = false;
  mutable int calls = 0, work_calls = 0;
  mutable double seconds = 0.0;
  mutable GridViewGainStats work{};
  explicit MeteredViewGain(const ViewGain* t = nullptr) : target(t) {}
  void evaluate(const Vec3& p, std::span<const double> yaws, std::span<double> gains,
                const ViewGainOptions& o) const override {
    const double t0 = bench_timing::threadCpuSeconds();
    target->evaluate(p, yaws, gains, o);
    seconds += bench_timing::threadCpuSeconds() - t0;
    ++calls;
    if (dynamic_cast<const GridViewGain*>(target)) {
      work += GridViewGain::lastStats();
      ++work_calls;
    }
  }
  void evaluateBatch(std::span<const ViewQuery> q, const ViewGainOptions& o) const override {
    if (!threaded_batches) return ViewGain::evaluateBatch(q, o);  // this->evaluate, in turn
    target->evaluateBatch(q, o);
    calls += int(q.size());
  }
  void reset() {
    calls = work_calls = 0;
    seconds = 0.0;
    work = {};
  }
};

namespace detail {
using Clock = std::chrono::steady_clock;
inline double msSince(Clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}
}  // namespace detail

inline Phases runEpisode(const std::string& scene_path, const Config& cfg) {
  using detail::Clock;
  using detail::msSince;
  constexpr double kResolution = 0.4;
  World world(scene_path, kResolution);
  const SceneDescription& scene = world.scene();
  const Rig rig = rigPreset("M3");
  MapConfig map_config;
  map_config.resolution = kResolution;
  map_config.classes = scene.classes;
  SemanticMap map(map_config);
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
  BircherGain bircher;
  SemanticGain semantic;
  const GainFunction* gain = &bircher;
  if (cfg.gain == Gain::kBircher) {
    bircher.configure(Params("gain"), services);
  } else {
    Params p("gain");
    p.set("preset", "vessel_bias");
    semantic.configure(p, services);
    gain = &semantic;
  }
  const GridViewGain grid(map, rig, *gain, scene.workspace);
  std::unique_ptr<ViewGain> later;
  if (cfg.later == Evaluator::kReference)
    later = std::make_unique<ReferenceViewGain>(map, rig, *gain, scene.workspace);
  MeteredViewGain view(&grid);
  view.threaded_batches = cfg.threaded_batches;
  services.view_gain = &view;
  services.seed = deriveSeed(1, "planner");
  rrt::Explorer planner(cfg.planner, services);
  const InverseModel inverse = sensor.inverseModel();
  RenderOptions render_options;
  render_options.rgb = false;  // the oracle reads labels only

  Phases out;
  Pose pose = scene.start;
  std::vector<Frame> frames;
  FrameFusion fusion;
  for (int it = 0; it < cfg.iterations; ++it) {
    if (it == cfg.switch_at && later) view.target = later.get();
    const bool record = it >= cfg.record_from;
    const auto t_it = Clock::now();
    auto t0 = Clock::now();
    world.renderer().renderRig(rig, pose, frames, render_options);
    applyRigNoise(sensor, rig, 1, it, frames);
    const double render_ms = msSince(t0);
    double segment_ms = 0.0, fuse_ms = 0.0;
    for (std::size_t c = 0; c < frames.size(); ++c) {
      t0 = Clock::now();
      fusion.segment(oracle, rig.cameras[c], frames[c], k_n);
      segment_ms += msSince(t0);
      t0 = Clock::now();
      fusion.fuse(map, sensor, inverse, rig.cameras[c], frames[c], 1, cfg.free_stride);
      fuse_ms += msSince(t0);
    }
    view.reset();
    t0 = Clock::now();
    const double c0 = bench_timing::threadCpuSeconds();
    const PlanResult plan = planner.plan(PlanRequest{pose, it, 0.0});
    const double plan_cpu = 1e3 * (bench_timing::threadCpuSeconds() - c0);
    const double plan_ms = msSince(t0);
    t0 = Clock::now();
    bool hit = false;
    if (plan.status == PlanStatus::kOk)
      for (const Pose& next : plan.path) {
        if (world.referee().sweepHits(pose.position, next.position, 0.5)) {
          hit = true;
          break;
        }
        pose = next;
      }
    const double act_ms = msSince(t0);
    if (record) {
      out.render.push_back(render_ms);
      out.segment.push_back(segment_ms);
      out.fuse.push_back(fuse_ms);
      out.plan.push_back(plan_ms);
      out.plan_cpu.push_back(plan_cpu);
      out.act.push_back(act_ms);
      out.total.push_back(msSince(t_it));
      out.nodes.push_back(double(planner.tree().size() - 1));
      out.gain_calls.push_back(view.calls);
      out.work += view.work;
      out.work_calls += std::size_t(view.work_calls);
    }
    out.collisions += hit ? 1 : 0;
    if (plan.status == PlanStatus::kNothingToGain) break;
  }
  return out;
}

}  // namespace nbv::bench_episode
