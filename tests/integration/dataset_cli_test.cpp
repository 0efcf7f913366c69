// `nbv-bench render` and `nbv-bench dataset` on scenes/ci_dock: the files, their sizes and pixel
// types, depth and labels against an in-process render of the same pose, the manifest's rows and
// pixel counts, byte-identical repeats, and what bad arguments do.
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <sstream>

#include "cli_runner.h"
#include "loop/run_config.h"
#include "loop/world.h"

namespace {

namespace fs = std::filesystem;

using Result = nbv::test::CliResult;
using nbv::test::runCli;

using nbv::test::slurp;

using nbv::test::lineCount;
using nbv::test::readCsv;
using nbv::test::scratch;
const std::string& kConfig = nbv::test::kCiDockConfig;

// The pose the CLI renders, rendered here through the same World.
std::vector<nbv::Frame> renderHere(const nbv::Pose& pose) {
  const nbv::RunConfig config = nbv::loadRunConfig(kConfig, {});
  const nbv::World world(config.scene_path, config.map_resolution);
  std::vector<nbv::Frame> frames;
  nbv::RenderOptions options;
  options.rgb = false;
  world.renderer().renderRig(config.rig, pose, frames, options);
  return frames;
}

TEST(RenderCli, WritesEveryCameraWithTheRightTypesDepthAndLabels) {
  const fs::path out = scratch("render_ci_dock");
  const Result r = runCli("-q render " + kConfig +
                          " --pose 2.5,0,2.5,10 --style B --seed 4 --out " + out.string());
  ASSERT_EQ(r.code, 0) << r.output;
  const auto doc = nlohmann::json::parse(slurp(out / "render.json"));
  EXPECT_EQ(doc["format"], "nbv-render/1");
  EXPECT_EQ(doc["style"], "B");
  EXPECT_EQ(doc["seed"], 4);
  EXPECT_DOUBLE_EQ(doc["pose"]["yaw_deg"].get<double>(), 10.0);
  EXPECT_EQ(doc["classes"].size(), 5u);
  EXPECT_EQ(doc["palette"].size(), 5u);
  ASSERT_EQ(doc["cameras"].size(), 3u);

  nbv::Pose pose;
  pose.position = nbv::Vec3(2.5, 0, 2.5);
  pose.yaw = 10.0 * M_PI / 180.0;
  const auto frames = renderHere(pose);
  ASSERT_EQ(frames.size(), 3u);
  for (std::size_t i = 0; i < frames.size(); ++i) {
    const std::string name = doc["cameras"][i]["name"];
    const std::string base = (out / name).string();
    const cv::Mat rgb = cv::imread(base + "_rgb.png", cv::IMREAD_UNCHANGED);
    const cv::Mat label = cv::imread(base + "_label.png", cv::IMREAD_UNCHANGED);
    const cv::Mat colour = cv::imread(base + "_label_color.png", cv::IMREAD_UNCHANGED);
    const cv::Mat depth = cv::imread(base + "_depth.png", cv::IMREAD_UNCHANGED);
    ASSERT_FALSE(rgb.empty() || label.empty() || colour.empty() || depth.empty()) << name;
    EXPECT_EQ(rgb.type(), CV_8UC3);
    EXPECT_EQ(label.type(), CV_8UC1);
    EXPECT_EQ(colour.type(), CV_8UC3);
    EXPECT_EQ(depth.type(), CV_16UC1);
    const nbv::Frame& f = frames[i];
    for (const cv::Mat* m : {&rgb, &label, &colour, &depth}) {
      EXPECT_EQ(m->cols, 512);
      EXPECT_EQ(m->rows, 288);
    }
    EXPECT_EQ(doc["cameras"][i]["intrinsics"]["width"], 512);
    int depth_mismatch = 0, label_mismatch = 0, colour_mismatch = 0, returns = 0;
    std::size_t pixel_sum = 0;
    for (const auto& [cls, n] : doc["cameras"][i]["pixels"].items())
      pixel_sum += n.get<std::size_t>();
    EXPECT_EQ(pixel_sum, 512u * 288u);
    for (int y = 0; y < f.height; ++y)
      for (int x = 0; x < f.width; ++x) {
        const std::size_t p = std::size_t(y) * f.width + x;
        const double d = f.depth[p];
        returns += d > 0;
        const int mm = d > 0 ? int(std::lround(d * 1000.0)) : 0;
        depth_mismatch += depth.at<std::uint16_t>(y, x) != mm;
        label_mismatch += label.at<std::uint8_t>(y, x) != f.labels[p];
        const auto& pal = doc["palette"][f.labels[p]];
        const cv::Vec3b bgr = colour.at<cv::Vec3b>(y, x);
        colour_mismatch += bgr[2] != pal[0].get<int>() || bgr[1] != pal[1].get<int>() ||
                           bgr[0] != pal[2].get<int>();
      }
    EXPECT_EQ(depth_mismatch, 0) << name;
    EXPECT_EQ(label_mismatch, 0) << name;
    EXPECT_EQ(colour_mismatch, 0) << name;
    EXPECT_GT(returns, 1000) << name << ": the dock should be in view";
  }
}

TEST(RenderCli, BadPoseStyleAndPlaceAreOneLineErrors) {
  const fs::path out = scratch("render_bad");
  for (const std::string& args :
       std::vector<std::string>{"--pose 1,2,x,0", "--pose 1,2,3", "--pose 1,2,3,4,5",
                                "--pose 200,0,2,0", "--pose 2.5,0,2.5,0 --style C"}) {
    const Result r = runCli("render " + kConfig + " " + args + " --out " + out.string());
    EXPECT_EQ(r.code, 2) << args << ": " << r.output;
    EXPECT_EQ(lineCount(r.output), 1) << args << ": " << r.output;
    EXPECT_EQ(r.output.rfind("nbv-bench: error: ", 0), 0u) << r.output;
  }
  EXPECT_FALSE(fs::exists(out));
}

TEST(RenderCli, APoseInsideAnObjectRendersWithAWarning) {
  const fs::path out = scratch("render_inside");
  // Inside the container of the CI dock.
  const Result r = runCli("-q render " + kConfig + " --pose 25.5,-3.9,1.4,0 --out " + out.string());
  EXPECT_EQ(r.code, 0) << r.output;
  EXPECT_NE(r.output.find("warning"), std::string::npos) << r.output;
  const auto doc = nlohmann::json::parse(slurp(out / "render.json"));
  EXPECT_FALSE(doc["warnings"].empty());
}

TEST(DatasetCli, ManifestImagesAndRepeatsExactly) {
  const fs::path a = scratch("dataset_a"), b = scratch("dataset_b");
  const std::string args = "-q dataset " + kConfig + " --views 5 --style A --seed 9 --out ";
  const Result ra = runCli(args + a.string());
  ASSERT_EQ(ra.code, 0) << ra.output;

  const auto doc = nlohmann::json::parse(slurp(a / "dataset.json"));
  EXPECT_EQ(doc["format"], "nbv-dataset/1");
  EXPECT_EQ(doc["views"], 5);
  EXPECT_EQ(doc["seed"], 9);
  EXPECT_EQ(doc["style"], "A");
  EXPECT_EQ(doc["width"], 512);
  EXPECT_EQ(doc["height"], 288);
  EXPECT_EQ(doc["pivot"], 0);
  EXPECT_EQ(doc["sky"], 1);
  EXPECT_EQ(doc["cameras"], nlohmann::json({"front", "left", "right"}));
  EXPECT_EQ(doc["classes"], nlohmann::json({"Unknown", "Sky", "Floor", "Vessel", "Harbor wall"}));

  const nbv::test::Csv csv = readCsv(a / "manifest.csv");
  ASSERT_EQ(csv.rows.size(), 5u * 3u);
  EXPECT_EQ(csv.header, (std::vector<std::string>{"image", "view", "camera", "x", "y", "z",
                                                  "yaw_deg", "px_Unknown", "px_Sky", "px_Floor",
                                                  "px_Vessel", "px_Harbor_wall"}));
  for (const std::vector<std::string>& row : csv.rows) {
    ASSERT_EQ(row.size(), csv.header.size());
    long sum = 0;
    for (std::size_t c = 7; c < row.size(); ++c) sum += std::stol(row[c]);
    EXPECT_EQ(sum, 512 * 288) << row[0];
    const std::string& stem = row[0];
    std::string view = row[1];
    view.insert(0, 6 - view.size(), '0');
    EXPECT_EQ(stem, view + "_" + row[2]);
    for (const char* sub : {"rgb", "labels", "labels_color", "depth"})
      EXPECT_TRUE(fs::is_regular_file(a / sub / (stem + ".png"))) << sub << "/" << stem;
    // The label image's own counts are the manifest's.
    const cv::Mat label =
        cv::imread((a / "labels" / (stem + ".png")).string(), cv::IMREAD_UNCHANGED);
    ASSERT_EQ(label.type(), CV_8UC1);
    for (int k = 0; k < 5; ++k)
      EXPECT_EQ(cv::countNonZero(label == k), std::stoi(row[7 + k])) << stem << " class " << k;
    EXPECT_EQ(cv::imread((a / "depth" / (stem + ".png")).string(), cv::IMREAD_UNCHANGED).type(),
              CV_16UC1);
    EXPECT_EQ(cv::imread((a / "rgb" / (stem + ".png")).string(), cv::IMREAD_UNCHANGED).type(),
              CV_8UC3);
  }

  const Result rb = runCli(args + b.string());
  ASSERT_EQ(rb.code, 0) << rb.output;
  std::size_t files = 0;
  for (const auto& e : fs::recursive_directory_iterator(a)) {
    if (!e.is_regular_file()) continue;
    ++files;
    const fs::path rel = fs::relative(e.path(), a);
    ASSERT_TRUE(fs::exists(b / rel)) << rel;
    EXPECT_EQ(slurp(e.path()), slurp(b / rel)) << rel << " differs between two runs";
  }
  EXPECT_EQ(files, 2u + 5u * 3u * 4u);
}

TEST(DatasetCli, RefusesANonEmptyFolderWithoutForceAndReplacesItWhole) {
  const fs::path out = scratch("dataset_force");
  fs::create_directories(out);
  std::ofstream(out / "notes.txt") << "mine\n";
  const std::string args = "dataset " + kConfig + " --views 2 --seed 1 --out " + out.string();
  Result r = runCli(args);
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_EQ(lineCount(r.output), 1) << r.output;
  r = runCli(args + " --force");
  EXPECT_EQ(r.code, 2) << "--force replaces only a previous dataset: " << r.output;
  EXPECT_EQ(slurp(out / "notes.txt"), "mine\n");

  fs::remove(out / "notes.txt");
  ASSERT_EQ(runCli("-q " + args).code, 0);
  ASSERT_EQ(
      runCli("-q dataset " + kConfig + " --views 1 --seed 1 --out " + out.string() + " --force")
          .code,
      0);
  EXPECT_EQ(readCsv(out / "manifest.csv").rows.size(), 3u) << "the old 2-view files are gone";
  EXPECT_FALSE(fs::exists(out / "rgb" / "000001_front.png"));
  for (const auto& e : fs::directory_iterator(out.parent_path()))
    EXPECT_EQ(e.path().filename().string().find(".dataset_force."), std::string::npos)
        << "staging left behind: " << e.path();
}

TEST(DatasetCli, BadArgumentsAreOneLineErrors) {
  const fs::path out = scratch("dataset_bad");
  for (const std::string& args :
       std::vector<std::string>{"--views 0", "--views 2 --style Z", "--views 2 --set rig=M7"}) {
    const Result r = runCli("dataset " + kConfig + " " + args + " --out " + out.string());
    EXPECT_EQ(r.code, 2) << args << ": " << r.output;
    EXPECT_EQ(lineCount(r.output), 1) << args << ": " << r.output;
  }
  EXPECT_FALSE(fs::exists(out));
}

}  // namespace
