// The shipped ONNX model gives the same logits in OpenCV 4.6 dnn as in PyTorch (the training
// export wrote the PyTorch side into shipyard_bisenet.parity.json), and its sidecar matches it.
// NBV_TEST_ONNX_MODELS may point at another folder with the same files (for development).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <opencv2/dnn.hpp>

#include "metrics/json_file.h"

namespace nbv {
namespace {

std::filesystem::path modelDir() {
  if (const char* env = std::getenv("NBV_TEST_ONNX_MODELS")) return env;
  return std::filesystem::path(NBV_SOURCE_DIR) / "plugins/segmenters/onnx/models";
}

TEST(OnnxParity, OpenCvDnnMatchesPyTorchLogits) {
  const auto dir = modelDir();
  const auto onnx = dir / "shipyard_bisenet.onnx";
  ASSERT_TRUE(std::filesystem::exists(onnx)) << onnx << " missing: the shipped model is required";
  const nlohmann::json parity = readJson((dir / "shipyard_bisenet.parity.json").string());
  const nlohmann::json side = readJson((dir / "shipyard_bisenet.json").string());
  const auto shape = side.at("input").get<std::vector<int>>();
  ASSERT_EQ(shape.size(), 4u);
  const int h = shape[2], w = shape[3];

  // x[c][y][x] = ((7*x + 13*y + 29*c) % 256) / 127.5 - 1, fed as is (already normalised).
  const int dims[4] = {1, 3, h, w};
  cv::Mat blob(4, dims, CV_32F);
  float* p = blob.ptr<float>();
  for (int c = 0; c < 3; ++c)
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x)
        p[(std::size_t(c) * h + y) * w + x] =
            float((7 * x + 13 * y + 29 * c) % 256) / 127.5f - 1.0f;

  cv::dnn::Net net = cv::dnn::readNetFromONNX(onnx.string());
  net.setPreferableBackend(cv::dnn::DNN_BACKEND_OPENCV);
  net.setPreferableTarget(cv::dnn::DNN_TARGET_CPU);
  net.setInput(blob);
  const cv::Mat out = net.forward();
  ASSERT_EQ(out.dims, 4);
  EXPECT_EQ(out.size[1], int(side.at("classes").size()));
  EXPECT_EQ(out.size[2], h);
  EXPECT_EQ(out.size[3], w);

  const int stride = parity.at("stride").get<int>();
  const auto expected = parity.at("logits").get<std::vector<double>>();
  const std::size_t total = out.total();
  ASSERT_EQ(expected.size(), (total + stride - 1) / stride);
  const float* got = out.ptr<float>();
  double worst = 0.0;
  std::size_t worst_at = 0;
  for (std::size_t i = 0; i < expected.size(); ++i) {
    const double d = std::abs(double(got[i * stride]) - expected[i]);
    if (d > worst) worst = d, worst_at = i * stride;
  }
  std::printf("onnx parity: %zu logits compared, max abs diff %.3g (flat index %zu)\n",
              expected.size(), worst, worst_at);
  EXPECT_LE(worst, 1e-3);
}

}  // namespace
}  // namespace nbv
