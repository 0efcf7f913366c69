// PNG output of rendered frames (OpenCV), written atomically so a reader never sees half a file.
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "render/renderer.h"

namespace nbv {

// 8-bit RGB colour image.
void writeRgbPng(const std::string& path, const Frame& frame);
// Labels drawn with one colour per class (colours[c], linear 0..1); kNoLabel and ids without a
// colour are black.
void writeLabelPalettePng(const std::string& path, const Frame& frame,
                          const std::vector<Eigen::Vector3f>& colours);
// Labels as raw 8-bit class ids (255 = no label), for datasets.
void writeLabelIdPng(const std::string& path, const Frame& frame);
// Depth as 16-bit millimetres, 0 = no return; depths beyond 65.535 m saturate.
void writeDepthPng(const std::string& path, const Frame& frame);

// Where a frame's four images go.
struct FrameImagePaths {
  std::string rgb, label, label_color, depth;
};
// <prefix>_rgb.png, <prefix>_label.png, <prefix>_label_color.png, <prefix>_depth.png.
FrameImagePaths framePaths(const std::string& prefix);
// RGB, raw label ids, the label palette (colours[c] per class) and 16-bit depth.
void writeFrameImages(const FrameImagePaths& paths, const Frame& frame,
                      const std::vector<Eigen::Vector3f>& colours);

}  // namespace nbv
