// `nbv-bench segeval` on a small dataset written here in the documented format: the oracle
// scores 1 everywhere, the confusion plugin's counts do not depend on the thread count, the onnx
// plugin runs on a dataset of another image size, and a dataset class the run lacks is bad input.
#include <gtest/gtest.h>
#include <nbv/services.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include "cli_runner.h"

namespace {

namespace fs = std::filesystem;

using Result = nbv::test::CliResult;
using nbv::test::runCli;

nlohmann::json readJson(const fs::path& p) {
  std::ifstream in(p);
  return nlohmann::json::parse(in);
}

const std::vector<std::string> kClasses = {"Unknown", "Sky", "Floor", "Vessel", "Harbor wall"};

// `images` images of w x h; labels from a seeded Rng, every 17th pixel 255 (no label).
// Returns the number of scored (labelled) pixels.
std::size_t writeDataset(const fs::path& dir, int images, int w, int h,
                         std::vector<std::string> classes = kClasses) {
  fs::remove_all(dir);
  for (const char* sub : {"rgb", "labels", "labels_color", "depth"})
    fs::create_directories(dir / sub);
  nlohmann::json info = {{"format", "nbv-dataset/1"},
                         {"scene", "test"},
                         {"scene_hash", "0"},
                         {"style", "A"},
                         {"seed", 1},
                         {"views", images},
                         {"width", w},
                         {"height", h},
                         {"classes", classes},
                         {"pivot", 0},
                         {"sky", 1},
                         {"cameras", {"front"}},
                         {"palette", nlohmann::json::array()}};
  std::ofstream(dir / "dataset.json") << info.dump(1);
  std::ofstream manifest(dir / "manifest.csv");
  manifest << "image,view,camera,x,y,z,yaw_deg\n";
  nbv::Rng rng(5);
  std::size_t labelled = 0;
  for (int i = 0; i < images; ++i) {
    char stem[32];
    std::snprintf(stem, sizeof(stem), "%06d_front", i);
    manifest << stem << "," << i << ",front,0,0,2,0\n";
    cv::Mat labels(h, w, CV_8UC1), rgb(h, w, CV_8UC3), depth(h, w, CV_16UC1);
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x) {
        const bool none = (y * w + x) % 17 == 0;
        const int c = int(rng.below(classes.size()));
        labels.at<std::uint8_t>(y, x) = none ? 255 : std::uint8_t(c);
        labelled += !none;
        rgb.at<cv::Vec3b>(y, x) = cv::Vec3b(std::uint8_t(40 * c), std::uint8_t(x), std::uint8_t(y));
        depth.at<std::uint16_t>(y, x) = std::uint16_t(1000 + 10 * x);
      }
    cv::imwrite((dir / "rgb" / (std::string(stem) + ".png")).string(), rgb);
    cv::imwrite((dir / "labels" / (std::string(stem) + ".png")).string(), labels);
    cv::imwrite((dir / "depth" / (std::string(stem) + ".png")).string(), depth);
  }
  return labelled;
}

fs::path writeConfig(const fs::path& dir, const std::string& segmenter) {
  fs::create_directories(dir);
  const fs::path cfg = dir / "segeval.yaml";
  std::ofstream(cfg) << "scene: " << NBV_SOURCE_DIR << "/scenes/ci_dock/scene.yaml\nrig: M1\n"
                     << "segmenter:\n"
                     << segmenter;
  return cfg;
}

const fs::path kRoot = fs::path(NBV_BINARY_DIR) / "test_segeval";

TEST(Segeval, OracleScoresOne) {
  const fs::path root = kRoot / "oracle_case";
  const std::size_t labelled = writeDataset(root / "data", 6, 40, 24);
  const fs::path cfg = writeConfig(root, "  type: oracle\n  confidence: 0.7\n");
  const fs::path out = root / "out";
  fs::remove_all(out);
  const Result r = runCli("-q segeval " + cfg.string() + " --data " + (root / "data").string() +
                          " --out " + out.string());
  ASSERT_EQ(r.code, 0) << r.output;
  const nlohmann::json j = readJson(out / "segeval.json");
  EXPECT_EQ(j["images"], 6);
  EXPECT_EQ(j["pixels"].get<std::size_t>(), labelled);
  EXPECT_DOUBLE_EQ(j["overall_accuracy"].get<double>(), 1.0);
  EXPECT_DOUBLE_EQ(j["mean_accuracy"].get<double>(), 1.0);
  EXPECT_DOUBLE_EQ(j["frequency_weighted_accuracy"].get<double>(), 1.0);
  EXPECT_DOUBLE_EQ(j["mean_iou"].get<double>(), 1.0);
  for (const auto& c : j["classes"]) EXPECT_DOUBLE_EQ(c["pixel_accuracy"].get<double>(), 1.0);
  EXPECT_TRUE(fs::exists(out / "confusion.csv"));
  const cv::Mat png = cv::imread((out / "confusion.png").string());
  EXPECT_FALSE(png.empty());
  EXPECT_NE(r.output.find("mean IoU 100.00"), std::string::npos) << r.output;
}

TEST(Segeval, ConfusionCountsDoNotDependOnThreads) {
  const fs::path root = kRoot / "confusion_case";
  writeDataset(root / "data", 6, 40, 24);
  const fs::path cfg = writeConfig(root, "  type: confusion\n  accuracy: 0.6\n");
  std::vector<nlohmann::json> confusion;
  for (int threads : {1, 2, 3}) {
    const fs::path out = root / ("out" + std::to_string(threads));
    const Result r = runCli("-q segeval " + cfg.string() + " --data " + (root / "data").string() +
                            " --out " + out.string() + " --threads " + std::to_string(threads));
    ASSERT_EQ(r.code, 0) << r.output;
    confusion.push_back(readJson(out / "segeval.json")["confusion"]);
  }
  EXPECT_EQ(confusion[0], confusion[1]);
  EXPECT_EQ(confusion[0], confusion[2]);
  EXPECT_NE(confusion[0][0][1], 0);  // it is noisy
}

TEST(Segeval, OnnxRunsOnAnotherImageSize) {
  const char* env = std::getenv("NBV_TEST_ONNX_MODELS");
  const std::string model =
      env ? std::string(env) + "/shipyard_bisenet.onnx" : std::string("shipped:shipyard_bisenet");
  const fs::path root = kRoot / "onnx_case";
  writeDataset(root / "data", 6, 40, 24);
  const fs::path cfg = writeConfig(root, "  type: onnx\n  model: " + model + "\n");
  const Result r = runCli("-q segeval " + cfg.string() + " --data " + (root / "data").string() +
                          " --out " + (root / "out").string());
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_TRUE(fs::exists(root / "out" / "segeval.json"));
}

TEST(Segeval, DatasetClassTheRunLacksIsBadInput) {
  std::vector<std::string> classes = kClasses;
  classes.push_back("Boat");
  const fs::path root = kRoot / "boat_case";
  writeDataset(root / "data", 1, 8, 4, classes);
  const fs::path cfg = writeConfig(root, "  type: oracle\n");
  const Result r = runCli("-q segeval " + cfg.string() + " --data " + (root / "data").string());
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_NE(r.output.find("class 'Boat' is not a class of the run"), std::string::npos) << r.output;
  EXPECT_EQ(std::count(r.output.begin(), r.output.end(), '\n'), 1) << r.output;

  const Result missing =
      runCli("-q segeval " + cfg.string() + " --data " + (root / "nowhere").string());
  EXPECT_EQ(missing.code, 2) << missing.output;
}

}  // namespace
