#include "loop/episode.h"

#include <unistd.h>

#include <chrono>
#include <cmath>
#include <ctime>
#include <filesystem>

#include "loop/frame_fusion.h"
#include "loop/run_manifest.h"
#include "loop/world.h"
#include "map/grid_view_gain.h"
#include "map/map_collision.h"
#include "map/map_view.h"
#include "map/panorama_view_gain.h"
#include "map/semantic_map.h"
#include "map/view_gain.h"
#include "metrics/json_file.h"
#include "metrics/table.h"
#include "plugin/guarded_plugins.h"
#include "render/image_io.h"

namespace nbv {
namespace {

namespace fs = std::filesystem;

MapConfig mapConfigOf(const RunConfig& c, const ClassSet& classes) {
  MapConfig m{c.map_resolution, c.occupied_threshold, 0.5f, classes, 10.0f};
  using Traversal = MapConfig::Traversal;
  m.parallel_fusion = c.fusion_traversal != "serial";
  m.traversal = c.fusion_traversal == "bundles" ? Traversal::kBundles
                : c.fusion_traversal == "rays"  ? Traversal::kRays
                : c.fusion_traversal == "projective" ? Traversal::kProjective
                                                     : Traversal::kAuto;
  return m;
}
using Clock = std::chrono::steady_clock;

double msSince(Clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

double wrapAngle(double a) {
  while (a > M_PI) a -= 2 * M_PI;
  while (a < -M_PI) a += 2 * M_PI;
  return a;
}

// images/step0007_front_rgb.png, _label.png (raw ids), _label_color.png, _depth.png (16-bit mm)
// per camera: the same four images as `nbv-bench render`.
void writeImages(const fs::path& dir, int step, const Rig& rig, const std::vector<Frame>& frames,
                 const std::vector<Eigen::Vector3f>& colours) {
  fs::create_directories(dir);
  char prefix[32];
  std::snprintf(prefix, sizeof(prefix), "step%04d_", step);
  for (std::size_t ci = 0; ci < frames.size(); ++ci) {
    writeFrameImages(framePaths((dir / (prefix + rig.cameras[ci].name)).string()), frames[ci],
                     colours);
  }
}

}  // namespace

struct Episode::State {
  const RunConfig& config;
  Logger& logger;
  World world;
  SemanticMap map;
  SemanticMapView map_view;
  MapCollisionChecker collision;
  std::unique_ptr<GuardedSensorModel> sensor;
  std::unique_ptr<GuardedSegmenter> segmenter;
  std::unique_ptr<GuardedGainFunction> gain;
  std::unique_ptr<ViewGain> view_gain;
  std::unique_ptr<GuardedPlanner> planner;
  std::vector<PluginUse> plugins;
  Services services;
  InverseModel inverse;

  State(const RunConfig& c, const PluginRegistry& registry, Logger& log)
      : config(c),
        logger(log),
        world(c.scene_path, c.map_resolution),
        map(mapConfigOf(c, world.scene().classes)),
        map_view(map, world.scene().workspace),
        collision(map) {
    const SceneDescription& scene = world.scene();
    services.classes = &scene.classes;
    services.rig = &config.rig;
    services.map = &map_view;
    services.collision = &collision;
    services.logger = &logger;
    services.workspace = scene.workspace;
    services.map_resolution = c.map_resolution;

    auto configure = [&](auto& plugin, const PluginConfig& pc, const char* kind) {
      Services s = services;
      s.seed = deriveSeed(config.seed, kind);
      plugin->configure(pc.params, s);
      plugins.push_back(describePlugin(registry, kind, pc));
    };
    sensor = createSensorModel(registry, c.sensor.type);
    configure(sensor, c.sensor, "sensor");
    segmenter = createSegmenter(registry, c.segmenter.type);
    configure(segmenter, c.segmenter, "segmenter");
    gain = createGainFunction(registry, c.gain.type);
    configure(gain, c.gain, "gain");
    if (c.view_gain_evaluator == "pixel_rays")
      view_gain = std::make_unique<MapViewGain>(map, config.rig, *gain, scene.workspace,
                                                MapViewGainOptions{c.view_gain_ray_stride, 0.0});
    else if (c.view_gain_evaluator == "grid")
      view_gain = std::make_unique<GridViewGain>(map, config.rig, *gain, scene.workspace);
    else
      view_gain = std::make_unique<PanoramaViewGain>(
          map, config.rig, *gain, scene.workspace,
          PanoramaViewGainOptions{c.view_gain_angular_step, 0.0});
    services.view_gain = view_gain.get();
    planner = createPlanner(registry, c.planner.type);
    configure(planner, c.planner, "planner");
    inverse = sensor->inverseModel();
  }
};

Episode::Episode(const RunConfig& config, const PluginRegistry& registry, Logger& logger)
    : s_(std::make_unique<State>(config, registry, logger)) {}

Episode::~Episode() = default;

void prepareOutputDir(const std::string& dir, bool force) {
  if (dir.empty()) throw std::runtime_error("no output folder given (--out DIR)");
  std::error_code ec;
  if (fs::exists(dir) && !fs::is_directory(dir))
    throw std::runtime_error(dir + ": exists and is not a folder");
  if (fs::exists(fs::path(dir) / "manifest.json") && !force)
    throw std::runtime_error(dir +
                             ": already holds a run (manifest.json); choose another --out "
                             "or pass --force to replace it");
  fs::create_directories(dir, ec);
  if (ec) throw std::runtime_error(dir + ": cannot create folder: " + ec.message());
}

nlohmann::json Episode::run(const EpisodeOptions& options) {
  State& s = *s_;
  const RunConfig& c = s.config;
  const SceneDescription& scene = s.world.scene();
  const ClassSet& classes = scene.classes;
  const int K = classes.size();
  // Map figures are counted in the assessment box (the dock: floor and walls included), which
  // contains the workspace the UAV flies in.
  const Bounds& ws = scene.assessment;

  prepareOutputDir(options.out_dir, options.force);
  const fs::path out(options.out_dir);
  nlohmann::json manifest = buildManifest(c, scene, s.plugins, options.command_line);
  manifest["status"] = "running";
  writeJson((out / "manifest.json").string(), manifest);

  std::vector<std::string> columns = {"iter",
                                      "sim_time_s",
                                      "x",
                                      "y",
                                      "z",
                                      "yaw",
                                      "path_length_m",
                                      "entropy_binary",
                                      "entropy_paper",
                                      "info_gain",
                                      "occupied_cells",
                                      "free_cells",
                                      "unknown_cells",
                                      "render_ms",
                                      "segment_ms",
                                      "map_ms",
                                      "plan_ms",
                                      "collisions",
                                      "plan_status",
                                      "plan_gain"};
  for (const auto& name : classes.names) columns.push_back("occupied_" + columnName(name));
  for (const auto& name : classes.names) columns.push_back("coverage_" + columnName(name));
  // The planner's own statistics become "planner_<key>" columns, fixed by its first answer.
  std::vector<std::string> stat_keys;
  Table metrics;
  Table trajectory({"iter", "sim_time_s", "x", "y", "z", "yaw", "collided"});

  Pose pose = scene.start;
  double sim_time = 0.0, path_length = 0.0;
  int collisions = 0, stuck = 0;
  std::string stop_reason = "step budget reached";
  const MapCounts initial = s.map.counts(ws);
  double prev_entropy = initial.entropy_binary;
  trajectory.addRow({0, 0, pose.position.x(), pose.position.y(), pose.position.z(), pose.yaw, 0});

  std::vector<Frame> frames;
  FrameFusion fusion;
  CollisionOptions referee_radius;

  auto finish = [&](const std::string& status, const std::string& error) {
    if (metrics.columns().empty()) metrics = Table(columns);
    metrics.writeCsv((out / "metrics.csv").string());
    trajectory.writeCsv((out / "trajectory.csv").string());
    manifest["status"] = status;
    if (!error.empty()) manifest["error"] = error;
    writeJson((out / "manifest.json").string(), manifest);
  };

  // RGB costs shading and shadow rays: only when the segmenter looks at it or images are kept.
  RenderOptions render_options;
  render_options.rgb = !s.segmenter->usesGroundTruth() || c.write_images;
  render_options.appearance =
      Appearance::make(parseRgbStyle(c.rgb_style), deriveSeed(c.seed, "appearance"));
  render_options.appearance.shadows = c.rgb_shadows;

  nlohmann::json summary;
  try {
    for (int it = 0; it < c.steps; ++it) {
      const auto t_step = Clock::now();
      // Sense.
      auto t0 = Clock::now();
      s.world.renderer().renderRig(c.rig, pose, frames, render_options);
      applyRigNoise(*s.sensor, c.rig, c.seed, it, frames);
      const double render_ms = msSince(t0);
      if (c.write_images) writeImages(out / "images", it, c.rig, frames, scene.class_colours);

      // Segment and fuse, camera by camera.
      double segment_ms = 0.0, map_ms = 0.0;
      for (std::size_t ci = 0; ci < frames.size(); ++ci) {
        t0 = Clock::now();
        fusion.segment(*s.segmenter, c.rig.cameras[ci], frames[ci], K);
        segment_ms += msSince(t0);
        t0 = Clock::now();
        fusion.fuse(s.map, *s.sensor, s.inverse, c.rig.cameras[ci], frames[ci],
                    c.fusion_pixel_stride, c.fusion_free_stride);
        map_ms += msSince(t0);
      }

      // Map statistics for this step (after fusion, before moving).
      const MapCounts counts = s.map.counts(ws);
      std::vector<double> occupied_per_class(K, 0.0);
      s.map.forEachObserved([&](const VoxelKey& key, const VoxelState& st) {
        if (st.occupancy == Occupancy::kOccupied && st.label < K &&
            ws.contains(s.map.coder().centre(key)))
          occupied_per_class[st.label] += 1.0;
      });
      std::vector<double> coverage(K, 0.0);
      for (int k = 0; k < K; ++k) {
        const auto& keys = s.world.surface().per_class[k];
        if (keys.empty()) {
          coverage[k] = std::nan("");
          continue;
        }
        std::size_t hit = 0;
        for (const auto& key : keys) hit += s.map.state(key).occupancy == Occupancy::kOccupied;
        coverage[k] = double(hit) / double(keys.size());
      }

      // Plan.
      t0 = Clock::now();
      PlanRequest req{pose, it, sim_time};
      const PlanResult plan = s.planner->plan(req);
      const double plan_ms = msSince(t0);

      // Act: fly the returned poses; the Bullet referee checks each leg against the ground truth.
      bool collided = false;
      if (plan.status == PlanStatus::kOk) {
        stuck = 0;
        for (const Pose& next : plan.path) {
          if (s.world.referee().sweepHits(pose.position, next.position, c.uav.radius)) {
            ++collisions;
            collided = true;
            s.logger.log(LogLevel::kWarning,
                         "step " + std::to_string(it) + ": referee collision on the leg to (" +
                             std::to_string(next.position.x()) + ", " +
                             std::to_string(next.position.y()) + ", " +
                             std::to_string(next.position.z()) + "); the UAV stays put");
            break;
          }
          const double dist = (next.position - pose.position).norm();
          const double turn = std::abs(wrapAngle(next.yaw - pose.yaw));
          sim_time += std::max(dist / c.uav.speed, turn / c.uav.yaw_rate);
          path_length += dist;
          pose = next;
        }
      } else if (plan.status == PlanStatus::kNoPath) {
        ++stuck;
      }
      trajectory.addRow({double(it + 1), sim_time, pose.position.x(), pose.position.y(),
                         pose.position.z(), pose.yaw, collided ? 1.0 : 0.0});

      std::vector<double> row = {double(it),
                                 sim_time,
                                 req.current.position.x(),
                                 req.current.position.y(),
                                 req.current.position.z(),
                                 req.current.yaw,
                                 path_length,
                                 counts.entropy_binary,
                                 counts.entropy_paper,
                                 prev_entropy - counts.entropy_binary,
                                 double(counts.occupied),
                                 double(counts.free),
                                 double(counts.unknown),
                                 render_ms,
                                 segment_ms,
                                 map_ms,
                                 plan_ms,
                                 double(collisions),
                                 double(int(plan.status)),
                                 plan.gain};
      prev_entropy = counts.entropy_binary;
      row.insert(row.end(), occupied_per_class.begin(), occupied_per_class.end());
      row.insert(row.end(), coverage.begin(), coverage.end());
      if (it == 0) {
        for (const auto& [key, value] : plan.stats) {
          stat_keys.push_back(key);
          columns.push_back("planner_" + columnName(key));
        }
        metrics = Table(columns);
      }
      for (const auto& key : stat_keys) {
        double v = std::nan("");
        for (const auto& [k, value] : plan.stats)
          if (k == key) v = value;
        row.push_back(v);
      }
      metrics.addRow(std::move(row));

      if (options.progress)
        options.progress(ProgressInfo{it + 1, c.steps, counts.occupied, counts.entropy_binary,
                                      collisions, msSince(t_step)});
      if (plan.status == PlanStatus::kNothingToGain) {
        stop_reason = "nothing left to gain: " + plan.reason;
        break;
      }
      if (stuck >= c.max_stuck_steps) {
        stop_reason = "no safe path for " + std::to_string(stuck) + " steps: " + plan.reason;
        break;
      }
    }

    summary = buildSummary(c, scene, s.plugins, s.inverse.name, metrics, initial, stop_reason,
                           s.world.surface());
    s.map.writeOt((out / "map.ot").string(), scene.class_colours);
    s.map.writePly((out / "map.ply").string(), scene.class_colours);
    s.map.write((out / "map.nbvmap").string());
    writeJson((out / "summary.json").string(), summary);
  } catch (const std::exception& e) {
    finish("failed", e.what());
    throw;
  }
  finish("completed", "");
  return summary;
}

}  // namespace nbv
