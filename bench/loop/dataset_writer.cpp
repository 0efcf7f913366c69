#include "loop/dataset_writer.h"

#include <nbv/services.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <mutex>

#include "loop/run_config.h"
#include "loop/run_manifest.h"
#include "loop/staged_folder.h"
#include "metrics/atomic_file.h"
#include "metrics/json_file.h"
#include "render/image_io.h"

namespace nbv {
namespace {

namespace fs = std::filesystem;
constexpr double kDeg = M_PI / 180.0;

nlohmann::json matrixJson(const Transform& t) {
  nlohmann::json rows = nlohmann::json::array();
  for (int r = 0; r < 4; ++r) {
    nlohmann::json row = nlohmann::json::array();
    for (int c = 0; c < 4; ++c) row.push_back(t.matrix()(r, c));
    rows.push_back(row);
  }
  return rows;
}

nlohmann::json classesJson(const SceneDescription& scene) {
  return {{"classes", scene.classes.names},
          {"pivot", scene.classes.pivot},
          {"sky", scene.classes.sky},
          {"palette", classPalette(scene)}};
}

// Both writers render with the same switches: every image, the appearance of (style, seed).
RenderOptions renderOptions(const ImageOutput& out, std::uint64_t seed) {
  RenderOptions options;
  options.appearance = Appearance::make(out.style, seed);
  options.appearance.shadows = out.shadows;
  return options;
}

std::string fixed(double v, int decimals) {
  char buf[64];
  std::snprintf(buf, sizeof(buf), "%.*f", decimals, v);
  const std::string s = buf;
  // One spelling of zero: "-0.000" and "0.000" are the same pose to a reader comparing text.
  return s.find_first_not_of("-0.") == std::string::npos && s[0] == '-' ? s.substr(1) : s;
}

}  // namespace

std::vector<std::array<int, 3>> classPalette(const SceneDescription& scene) {
  std::vector<std::array<int, 3>> palette;
  for (const Eigen::Vector3f& c : scene.class_colours) {
    std::array<int, 3> rgb{};
    for (int i = 0; i < 3; ++i) rgb[i] = int(std::lround(std::clamp(c[i], 0.0f, 1.0f) * 255.0f));
    palette.push_back(rgb);
  }
  return palette;
}

std::vector<std::size_t> labelCounts(const Frame& frame, int num_classes) {
  std::vector<std::size_t> counts(std::max(0, num_classes), 0);
  for (const std::uint8_t l : frame.labels)
    if (l < counts.size()) ++counts[l];
  return counts;
}

std::string imageStem(int view, const std::string& camera) {
  char buf[16];
  std::snprintf(buf, sizeof(buf), "%06d_", view);
  return buf + camera;
}

FrameImagePaths datasetImagePaths(const std::string& dir, const std::string& stem) {
  const fs::path d(dir);
  const std::string png = stem + ".png";
  return {(d / "rgb" / png).string(), (d / "labels" / png).string(),
          (d / "labels_color" / png).string(), (d / "depth" / png).string()};
}

std::string pixelColumn(const std::string& class_name) {
  std::string s = "px_" + class_name;
  std::replace(s.begin(), s.end(), ' ', '_');
  return s;
}

nlohmann::json writeRenderFolder(const ImageOutput& out, const Renderer& renderer,
                                 const SceneDescription& scene, const Rig& rig, const Pose& pose,
                                 const std::vector<std::string>& warnings) {
  StagedFolder folder(out.out_dir, out.force, "render.json");
  std::vector<Frame> frames;
  renderer.renderRig(rig, pose, frames, renderOptions(out, out.seed));

  nlohmann::json doc = classesJson(scene);
  doc["format"] = kRenderFormat;
  doc["scene"] = out.scene_path;
  doc["scene_hash"] = scene.hash;
  doc["pose"] = {{"x", pose.position.x()},
                 {"y", pose.position.y()},
                 {"z", pose.position.z()},
                 {"yaw_deg", pose.yaw / kDeg}};
  doc["style"] = rgbStyleName(out.style);
  doc["seed"] = out.seed;
  doc["shadows"] = out.shadows;
  doc["warnings"] = warnings;
  doc["cameras"] = nlohmann::json::array();
  const std::string base = (folder.staging() / "").string();
  for (std::size_t i = 0; i < frames.size(); ++i) {
    const Camera& cam = rig.cameras[i];
    const std::string& n = cam.name;
    writeFrameImages(framePaths(base + n), frames[i], scene.class_colours);
    nlohmann::json pixels;
    const auto counts = labelCounts(frames[i], scene.classes.size());
    for (int c = 0; c < scene.classes.size(); ++c) pixels[scene.classes.names[c]] = counts[c];
    doc["cameras"].push_back({{"name", n},
                              {"intrinsics", intrinsicsJson(cam.intrinsics)},
                              {"body_T_camera", matrixJson(cam.body_T_camera)},
                              {"world_T_camera", matrixJson(frames[i].world_T_camera)},
                              {"pixels", pixels}});
  }
  writeJson((folder.staging() / "render.json").string(), doc);
  folder.commit();
  return doc;
}

void writeDataset(const ImageOutput& out, const Renderer& renderer, const SceneDescription& scene,
                  const Rig& rig, const std::vector<DatasetView>& views,
                  const std::function<void(int, int)>& progress) {
  if (rig.cameras.empty()) throw ConfigError("the rig has no cameras");
  const CameraIntrinsics& k0 = rig.cameras.front().intrinsics;
  for (const Camera& cam : rig.cameras)
    if (cam.intrinsics.width != k0.width || cam.intrinsics.height != k0.height)
      throw ConfigError("a dataset needs one image size for all cameras; camera '" + cam.name +
                        "' is " + std::to_string(cam.intrinsics.width) + " x " +
                        std::to_string(cam.intrinsics.height) + ", camera '" +
                        rig.cameras.front().name + "' " + std::to_string(k0.width) + " x " +
                        std::to_string(k0.height));
  StagedFolder folder(out.out_dir, out.force, "dataset.json");
  const fs::path root = folder.staging();
  const FrameImagePaths any = datasetImagePaths(root.string(), "any");
  for (const std::string* file : {&any.rgb, &any.label, &any.label_color, &any.depth})
    fs::create_directories(fs::path(*file).parent_path());

  const int K = scene.classes.size();
  const int n_views = int(views.size());
  // One CSV line per image, filled by whichever thread renders the view.
  std::vector<std::string> lines(views.size() * rig.cameras.size());
  std::mutex progress_mutex;
  int done = 0;
  tbb::parallel_for(0, n_views, [&](int v) {
    const Pose& pose = views[v].pose;
    std::vector<Frame> frames;
    const RenderOptions options = renderOptions(out, deriveSeed(out.seed, std::to_string(v)));
    // While it waits for its tiles, a thread picks up no other view, so at most one view's frames
    // per thread are alive.
    tbb::this_task_arena::isolate([&] { renderer.renderRig(rig, pose, frames, options); });
    for (std::size_t c = 0; c < frames.size(); ++c) {
      const std::string stem = imageStem(v, rig.cameras[c].name);
      writeFrameImages(datasetImagePaths(root.string(), stem), frames[c], scene.class_colours);
      std::string line = stem + "," + std::to_string(v) + "," + rig.cameras[c].name + "," +
                         fixed(pose.position.x(), 3) + "," + fixed(pose.position.y(), 3) + "," +
                         fixed(pose.position.z(), 3) + "," + fixed(pose.yaw / kDeg, 2);
      for (const std::size_t n : labelCounts(frames[c], K))
        line.append(",").append(std::to_string(n));
      lines[std::size_t(v) * rig.cameras.size() + c] = std::move(line);
    }
    if (progress) {
      std::lock_guard<std::mutex> lock(progress_mutex);
      progress(++done, n_views);
    }
  });

  writeFileAtomically((root / "manifest.csv").string(), [&](std::ostream& csv) {
    csv << "image,view,camera,x,y,z,yaw_deg";
    for (const auto& name : scene.classes.names) csv << "," << pixelColumn(name);
    csv << "\n";
    for (const auto& line : lines) csv << line << "\n";
  });
  nlohmann::json doc = classesJson(scene);
  doc["format"] = kDatasetFormat;
  doc["scene"] = out.scene_path;
  doc["scene_hash"] = scene.hash;
  doc["style"] = rgbStyleName(out.style);
  doc["seed"] = out.seed;
  doc["views"] = n_views;
  doc["width"] = k0.width;
  doc["height"] = k0.height;
  nlohmann::json cameras = nlohmann::json::array();
  for (const Camera& cam : rig.cameras) cameras.push_back(cam.name);
  doc["cameras"] = cameras;
  writeJson((root / "dataset.json").string(), doc);
  folder.commit();
}

}  // namespace nbv
