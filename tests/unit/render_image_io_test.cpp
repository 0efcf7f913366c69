// PNG writers: exact round trips through OpenCV, atomic writes.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <opencv2/imgcodecs.hpp>

#include "render/image_io.h"

namespace nbv {
namespace {

namespace fs = std::filesystem;

Frame tinyFrame() {
  Frame f;
  f.width = 3;
  f.height = 2;
  f.depth = {0.0f, 1.2344f, 70.0f, 0.001f, 2.0f, 65.535f};
  f.labels = {0, 1, 2, 3, 4, kNoLabel};
  f.rgb = {255, 0, 0, 0, 255, 0, 0, 0, 255, 10, 20, 30, 40, 50, 60, 70, 80, 90};
  return f;
}

class RenderImageIo : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("nbv_image_io_" + std::to_string(::getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string path(const std::string& name) const { return (dir_ / name).string(); }
  fs::path dir_;
};

TEST_F(RenderImageIo, DepthMillimetres16Bit) {
  writeDepthPng(path("d.png"), tinyFrame());
  const cv::Mat d = cv::imread(path("d.png"), cv::IMREAD_UNCHANGED);
  ASSERT_EQ(d.type(), CV_16UC1);
  ASSERT_EQ(d.cols, 3);
  ASSERT_EQ(d.rows, 2);
  EXPECT_EQ(d.at<std::uint16_t>(0, 0), 0);      // no return
  EXPECT_EQ(d.at<std::uint16_t>(0, 1), 1234);   // 1.2344 m
  EXPECT_EQ(d.at<std::uint16_t>(0, 2), 65535);  // saturated
  EXPECT_EQ(d.at<std::uint16_t>(1, 0), 1);
  EXPECT_EQ(d.at<std::uint16_t>(1, 1), 2000);
  EXPECT_EQ(d.at<std::uint16_t>(1, 2), 65535);
}

TEST_F(RenderImageIo, RgbAndLabels) {
  const Frame f = tinyFrame();
  writeRgbPng(path("rgb.png"), f);
  const cv::Mat bgr = cv::imread(path("rgb.png"), cv::IMREAD_COLOR);
  ASSERT_EQ(bgr.type(), CV_8UC3);
  EXPECT_EQ(bgr.at<cv::Vec3b>(0, 0), cv::Vec3b(0, 0, 255));  // red
  EXPECT_EQ(bgr.at<cv::Vec3b>(1, 2), cv::Vec3b(90, 80, 70));

  writeLabelIdPng(path("ids.png"), f);
  const cv::Mat ids = cv::imread(path("ids.png"), cv::IMREAD_UNCHANGED);
  ASSERT_EQ(ids.type(), CV_8UC1);
  for (int i = 0; i < 6; ++i) EXPECT_EQ(ids.at<std::uint8_t>(i / 3, i % 3), f.labels[i]);

  const std::vector<Eigen::Vector3f> colours = {
      {0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}, {1, 1, 1}};
  writeLabelPalettePng(path("pal.png"), f, colours);
  const cv::Mat pal = cv::imread(path("pal.png"), cv::IMREAD_COLOR);
  EXPECT_EQ(pal.at<cv::Vec3b>(0, 1), cv::Vec3b(0, 0, 255));
  EXPECT_EQ(pal.at<cv::Vec3b>(1, 0), cv::Vec3b(255, 0, 0));
  EXPECT_EQ(pal.at<cv::Vec3b>(1, 1), cv::Vec3b(255, 255, 255));
  EXPECT_EQ(pal.at<cv::Vec3b>(1, 2), cv::Vec3b(0, 0, 0));  // no label

  // Only the final files: no temporaries left behind.
  std::size_t files = 0;
  for (const auto& e : fs::directory_iterator(dir_)) files += e.is_regular_file();
  EXPECT_EQ(files, 3u);
}

TEST_F(RenderImageIo, MissingImageIsAnError) {
  Frame f = tinyFrame();
  f.depth.clear();
  EXPECT_THROW(writeDepthPng(path("d.png"), f), std::invalid_argument);
  EXPECT_FALSE(fs::exists(path("d.png")));
}

}  // namespace
}  // namespace nbv
