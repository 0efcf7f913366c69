#include "app/dataset_reader.h"

#include <filesystem>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <sstream>

#include "loop/dataset_writer.h"
#include "loop/run_config.h"
#include "metrics/json_file.h"

namespace nbv {
namespace {

namespace fs = std::filesystem;

std::vector<std::string> splitCsv(const std::string& line) {
  std::vector<std::string> out;
  std::stringstream s(line);
  std::string cell;
  while (std::getline(s, cell, ',')) out.push_back(cell);
  if (!line.empty() && line.back() == ',') out.emplace_back();
  return out;
}

cv::Mat readPng(const fs::path& path, int flags, int type, const DatasetInfo& info,
                const char* what) {
  if (!fs::is_regular_file(path)) throw ConfigError(path.string() + ": missing " + what + " image");
  cv::Mat m = cv::imread(path.string(), flags);
  if (m.empty()) throw ConfigError(path.string() + ": cannot read the " + what + " PNG");
  if (m.type() != type)
    throw ConfigError(path.string() + ": " + what + " image has the wrong pixel type (expected " +
                      cv::typeToString(type) + ", got " + cv::typeToString(m.type()) + ")");
  if (m.cols != info.width || m.rows != info.height)
    throw ConfigError(path.string() + ": " + what + " image is " + std::to_string(m.cols) + "x" +
                      std::to_string(m.rows) + ", dataset.json says " + std::to_string(info.width) +
                      "x" + std::to_string(info.height));
  return m;
}

}  // namespace

DatasetInfo readDatasetInfo(const std::string& dir) {
  DatasetInfo info;
  info.dir = dir;
  const fs::path json_path = fs::path(dir) / "dataset.json";
  if (!fs::is_regular_file(json_path))
    throw ConfigError(dir +
                      ": not a dataset folder (no dataset.json); make one with nbv-bench dataset");
  nlohmann::json j;
  try {
    j = readJson(json_path.string());
    if (j.value("format", "") != "nbv-dataset/1")
      throw ConfigError(json_path.string() + ": format '" + j.value("format", "") +
                        "', expected 'nbv-dataset/1'");
    info.classes = j.at("classes").get<std::vector<std::string>>();
    info.width = j.at("width").get<int>();
    info.height = j.at("height").get<int>();
    info.style = j.value("style", "");
  } catch (const nlohmann::json::exception& e) {
    throw ConfigError(json_path.string() + ": " + e.what());
  } catch (const std::runtime_error& e) {
    throw ConfigError(e.what());
  }
  if (info.classes.empty()) throw ConfigError(json_path.string() + ": 'classes' is empty");

  const fs::path manifest = fs::path(dir) / "manifest.csv";
  std::ifstream in(manifest);
  if (!in) throw ConfigError(manifest.string() + ": missing (one row per image)");
  std::string line;
  std::getline(in, line);
  const auto header = splitCsv(line);
  int image_col = -1, camera_col = -1;
  for (int c = 0; c < int(header.size()); ++c) {
    if (header[c] == "image") image_col = c;
    if (header[c] == "camera") camera_col = c;
  }
  if (image_col < 0) throw ConfigError(manifest.string() + ":1: no 'image' column");
  int row = 1;
  while (std::getline(in, line)) {
    ++row;
    if (line.empty()) continue;
    const auto cells = splitCsv(line);
    if (int(cells.size()) <= image_col || cells[image_col].empty())
      throw ConfigError(manifest.string() + ":" + std::to_string(row) + ": no image name");
    info.images.push_back(cells[image_col]);
    info.cameras.push_back(camera_col >= 0 && camera_col < int(cells.size()) ? cells[camera_col]
                                                                             : "");
  }
  if (info.images.empty()) throw ConfigError(manifest.string() + ": lists no images");
  return info;
}

DatasetImage readDatasetImage(const DatasetInfo& info, std::size_t i) {
  const FrameImagePaths paths = datasetImagePaths(info.dir, info.images.at(i));
  DatasetImage image;
  const cv::Mat bgr = readPng(paths.rgb, cv::IMREAD_COLOR, CV_8UC3, info, "rgb");
  cv::cvtColor(bgr, image.rgb, cv::COLOR_BGR2RGB);
  image.labels = readPng(paths.label, cv::IMREAD_UNCHANGED, CV_8UC1, info, "label");
  const fs::path depth = paths.depth;
  if (fs::is_regular_file(depth)) {
    const cv::Mat mm = readPng(depth, cv::IMREAD_UNCHANGED, CV_16UC1, info, "depth");
    mm.convertTo(image.depth, CV_32F, 1e-3);
  }
  return image;
}

}  // namespace nbv
