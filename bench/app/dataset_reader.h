// Reading a dataset folder written by `nbv-bench dataset` (format "nbv-dataset/1": dataset.json,
// manifest.csv, rgb/ labels/ depth/ PNGs; see the README). Problems are ConfigErrors (bad input).
#pragma once

#include <opencv2/core.hpp>
#include <string>
#include <vector>

namespace nbv {

struct DatasetInfo {
  std::string dir;
  std::vector<std::string> classes;  // id = index
  int width = 0, height = 0;
  std::string style;
  std::vector<std::string> images;   // file stems, in manifest order
  std::vector<std::string> cameras;  // camera name per image ("" when the manifest has none)
};

DatasetInfo readDatasetInfo(const std::string& dir);

struct DatasetImage {
  cv::Mat rgb;     // CV_8UC3, R G B
  cv::Mat labels;  // CV_8UC1, dataset class ids
  cv::Mat depth;   // CV_32FC1, metres, 0 = no return (empty when the dataset has no depth PNG)
};

// Image `i` of the dataset; throws ConfigError naming the file when it is missing or malformed.
DatasetImage readDatasetImage(const DatasetInfo& info, std::size_t i);

}  // namespace nbv
