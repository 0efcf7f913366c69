// Rendered images on disk: one pose of the rig (`nbv-bench render`) and datasets of many views
// (`nbv-bench dataset`, the format in README "Dataset format"). Depth and labels are the ground
// truth of the renderer, RGB has the look of Appearance::make(style, seed).
#pragma once

#include <nbv/types.h>

#include <array>
#include <cstdint>
#include <functional>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "loop/dataset_views.h"
#include "render/appearance.h"
#include "render/image_io.h"
#include "render/renderer.h"
#include "scene/scene.h"

namespace nbv {

inline constexpr const char* kDatasetFormat = "nbv-dataset/1";
inline constexpr const char* kRenderFormat = "nbv-render/1";

// The label-colour PNGs' colour of each class, 0..255.
std::vector<std::array<int, 3>> classPalette(const SceneDescription& scene);
// Pixels of each class in a label image (ids outside the class list are not counted).
std::vector<std::size_t> labelCounts(const Frame& frame, int num_classes);
// "000012_front": the image stem of a dataset view and camera.
std::string imageStem(int view, const std::string& camera);
// A dataset image's four files: DIR/rgb/<stem>.png, labels/, labels_color/, depth/.
FrameImagePaths datasetImagePaths(const std::string& dir, const std::string& stem);
// "Harbor wall" -> "px_Harbor_wall".
std::string pixelColumn(const std::string& class_name);

struct ImageOutput {
  std::string out_dir;
  bool force = false;
  RgbStyle style = RgbStyle::kA;
  std::uint64_t seed = 1;
  bool shadows = true;
  std::string scene_path;  // recorded in the JSON
};

// DIR/<camera>_{rgb,label,label_color,depth}.png and DIR/render.json for the rig at `pose`.
// `warnings` go into render.json. Returns render.json's content.
nlohmann::json writeRenderFolder(const ImageOutput& out, const Renderer& renderer,
                                 const SceneDescription& scene, const Rig& rig, const Pose& pose,
                                 const std::vector<std::string>& warnings);

// The dataset of `views` x all cameras; `progress(done, total)` is called after each view (from
// worker threads, serialised). Views render in parallel; the files do not depend on the order.
void writeDataset(const ImageOutput& out, const Renderer& renderer, const SceneDescription& scene,
                  const Rig& rig, const std::vector<DatasetView>& views,
                  const std::function<void(int, int)>& progress = {});

}  // namespace nbv
