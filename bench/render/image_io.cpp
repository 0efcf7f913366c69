#include "render/image_io.h"

#include <algorithm>
#include <cmath>
#include <opencv2/imgcodecs.hpp>
#include <stdexcept>

#include "metrics/atomic_file.h"

namespace nbv {
namespace {

// Encoding in memory keeps the temporary's name free of the .png extension imwrite needs.
void writePng(const std::string& path, const cv::Mat& image) {
  std::vector<std::uint8_t> bytes;
  if (!cv::imencode(".png", image, bytes))
    throw std::runtime_error("cannot encode PNG for " + path);
  writeFileAtomically(path, [&](std::ostream& out) {
    out.write(reinterpret_cast<const char*>(bytes.data()), std::streamsize(bytes.size()));
  });
}

void require(const Frame& frame, std::size_t have, std::size_t per_pixel, const std::string& what,
             const std::string& path) {
  if (have != std::size_t(frame.width) * frame.height * per_pixel || frame.width <= 0)
    throw std::invalid_argument("cannot write " + path + ": the frame has no " + what + " image");
}

std::uint8_t byte(float v) { return std::uint8_t(std::lround(std::clamp(v, 0.0f, 1.0f) * 255.0f)); }

}  // namespace

void writeRgbPng(const std::string& path, const Frame& frame) {
  require(frame, frame.rgb.size(), 3, "rgb", path);
  cv::Mat bgr(frame.height, frame.width, CV_8UC3);
  for (int y = 0; y < frame.height; ++y)
    for (int x = 0; x < frame.width; ++x) {
      const std::uint8_t* p = &frame.rgb[3 * (std::size_t(y) * frame.width + x)];
      bgr.at<cv::Vec3b>(y, x) = cv::Vec3b(p[2], p[1], p[0]);
    }
  writePng(path, bgr);
}

void writeLabelPalettePng(const std::string& path, const Frame& frame,
                          const std::vector<Eigen::Vector3f>& colours) {
  require(frame, frame.labels.size(), 1, "label", path);
  cv::Mat bgr(frame.height, frame.width, CV_8UC3, cv::Scalar(0, 0, 0));
  for (int y = 0; y < frame.height; ++y)
    for (int x = 0; x < frame.width; ++x) {
      const std::uint8_t l = frame.labels[std::size_t(y) * frame.width + x];
      if (l >= colours.size()) continue;
      bgr.at<cv::Vec3b>(y, x) =
          cv::Vec3b(byte(colours[l].z()), byte(colours[l].y()), byte(colours[l].x()));
    }
  writePng(path, bgr);
}

void writeLabelIdPng(const std::string& path, const Frame& frame) {
  require(frame, frame.labels.size(), 1, "label", path);
  const cv::Mat ids(frame.height, frame.width, CV_8UC1,
                    const_cast<std::uint8_t*>(frame.labels.data()));
  writePng(path, ids);
}

void writeDepthPng(const std::string& path, const Frame& frame) {
  require(frame, frame.depth.size(), 1, "depth", path);
  cv::Mat mm(frame.height, frame.width, CV_16UC1);
  for (int y = 0; y < frame.height; ++y)
    for (int x = 0; x < frame.width; ++x) {
      const float d = frame.depth[std::size_t(y) * frame.width + x];
      mm.at<std::uint16_t>(y, x) =
          d > 0.0f ? std::uint16_t(std::min(65535.0, std::round(double(d) * 1000.0))) : 0;
    }
  writePng(path, mm);
}

FrameImagePaths framePaths(const std::string& prefix) {
  return {prefix + "_rgb.png", prefix + "_label.png", prefix + "_label_color.png",
          prefix + "_depth.png"};
}

void writeFrameImages(const FrameImagePaths& paths, const Frame& frame,
                      const std::vector<Eigen::Vector3f>& colours) {
  writeRgbPng(paths.rgb, frame);
  writeLabelIdPng(paths.label, frame);
  writeLabelPalettePng(paths.label_color, frame, colours);
  writeDepthPng(paths.depth, frame);
}

}  // namespace nbv
