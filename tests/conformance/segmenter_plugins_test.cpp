// The `confusion` and `onnx` segmenters loaded as plugins: found, their bad inputs give one-line
// errors naming the plugin and the key, and `onnx` maps the model's classes onto the run's by
// name (missing run classes 0, extra model classes folded into the pivot).
// NBV_TEST_ONNX_MODELS may point at another folder holding shipyard_bisenet.* (development).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>

#include "loop/service_kit.h"
#include "built_plugins.h"
#include "plugin/guarded_plugins.h"
#include "plugins/segmenters/onnx/onnx_segmenter.h"
#include "render/rig.h"

namespace nbv {
namespace {

const PluginRegistry& registry() { return test::builtPlugins(); }

std::string modelDir() {
  if (const char* env = std::getenv("NBV_TEST_ONNX_MODELS")) return env;
  return NBV_SOURCE_DIR "/plugins/segmenters/onnx/models";
}
std::string modelPath() { return modelDir() + "/shipyard_bisenet.onnx"; }

Params onnxParams() {
  Params p("segmenter 'onnx'");
  p.set("model", modelPath(), "run.yaml:7");
  return p;
}

std::string configureError(const std::string& type, const Params& p, const ClassSet& classes) {
  ServiceKit kit(classes, Bounds{Vec3(-4, -4, 0), Vec3(4, 4, 4)}, rigPreset("M1"), nullptr);
  auto seg = createSegmenter(registry(), type);
  try {
    seg->configure(p, kit.services());
  } catch (const std::exception& e) {
    return e.what();
  }
  return "";
}

void expectOneLineNaming(const std::string& e, const std::string& plugin, const std::string& key) {
  EXPECT_NE(e.find("segmenter '" + plugin + "'"), std::string::npos) << e;
  EXPECT_NE(e.find("key '" + key + "'"), std::string::npos) << e;
  EXPECT_EQ(e.find('\n'), std::string::npos) << e;
}

TEST(SegmenterPlugins, BothAreFound) {
  EXPECT_NO_THROW(registry().find(PluginKind::kSegmenter, "confusion"));
  EXPECT_NO_THROW(registry().find(PluginKind::kSegmenter, "onnx"));
}

TEST(SegmenterPlugins, ShippedModelIsTheDefault) {
  ASSERT_TRUE(std::filesystem::exists(modelPath())) << modelPath() << " missing";
  if (std::getenv("NBV_TEST_ONNX_MODELS")) GTEST_SKIP() << "development model folder in use";
  EXPECT_EQ(configureError("onnx", Params("segmenter 'onnx'"), paperClasses()), "");
}

TEST(SegmenterPlugins, ConfusionRejectsANonStochasticMatrix) {
  Params p("segmenter 'confusion'");
  ParamValue v{"", {"0.5", "0.5", "0", "0", "0.1"}, true, "run.yaml:9"};
  p.set("matrix.Vessel", v);
  const std::string e = configureError("confusion", p, paperClasses());
  expectOneLineNaming(e, "confusion", "matrix.Vessel");
  EXPECT_NE(e.find("run.yaml:9"), std::string::npos) << e;
}

TEST(SegmenterPlugins, OnnxMissingModel) {
  Params p("segmenter 'onnx'");
  p.set("model", "/nonexistent/net.onnx", "run.yaml:7");
  std::string e = configureError("onnx", p, paperClasses());
  expectOneLineNaming(e, "onnx", "model");
  EXPECT_NE(e.find("/nonexistent/net.onnx"), std::string::npos) << e;
  Params shipped("segmenter 'onnx'");
  shipped.set("model", "shipped:no_such_net", "run.yaml:7");
  e = configureError("onnx", shipped, paperClasses());
  expectOneLineNaming(e, "onnx", "model");
  EXPECT_NE(e.find("no shipped model 'no_such_net'"), std::string::npos) << e;
}

TEST(SegmenterPlugins, OnnxNotAnOnnxFile) {
  const std::string junk = std::string(NBV_BINARY_DIR) + "/not_a_model.onnx";
  { std::ofstream(junk) << "not a protobuf"; }
  Params p("segmenter 'onnx'");
  p.set("model", junk, "run.yaml:7");
  p.set("classes", ParamValue{"", {"Unknown"}, true, "run.yaml:8"});
  expectOneLineNaming(configureError("onnx", p, paperClasses()), "onnx", "model");
}

TEST(SegmenterPlugins, OnnxWrongTensorShapes) {
  Params classes = onnxParams();
  classes.set("classes", ParamValue{"", {"Unknown", "Sky", "Vessel"}, true, "run.yaml:8"});
  std::string e = configureError("onnx", classes, paperClasses());
  expectOneLineNaming(e, "onnx", "classes");
  EXPECT_NE(e.find("3 classes are listed"), std::string::npos) << e;

  // A fully convolutional net runs at other input sizes, so only a size that cannot be is an error.
  Params width = onnxParams();
  width.set("width", "0", "run.yaml:9");
  e = configureError("onnx", width, paperClasses());
  expectOneLineNaming(e, "onnx", "width");

  Params mean = onnxParams();
  mean.set("mean", ParamValue{"", {"0.5", "0.5"}, true, "run.yaml:10"});
  expectOneLineNaming(configureError("onnx", mean, paperClasses()), "onnx", "mean");
}

// A run whose classes differ from the model's: Floor and Harbor wall are not in the run (they
// fold into the pivot Unknown), Boat is not in the model (probability 0).
TEST(SegmenterPlugins, OnnxMapsModelClassesByName) {
  ClassSet run;
  run.names = {"Boat", "Unknown", "Vessel", "Sky"};
  run.pivot = 1;
  run.sky = 3;
  ServiceKit kit(run, Bounds{Vec3(-4, -4, 0), Vec3(4, 4, 4)}, rigPreset("M1"), nullptr);
  auto seg = createSegmenter(registry(), "onnx");
  Params p = onnxParams();
  seg->configure(p, kit.services());

  OnnxSegmenter direct;
  Params q = onnxParams();
  ClassSet model_classes = paperClasses();
  Services s = kit.services();
  s.classes = &model_classes;
  direct.configure(q, s);
  ASSERT_EQ(direct.modelClasses(), paperClasses().names) << "test assumes the paper's classes";

  // A camera-sized (not network-sized) image exercises both resizes.
  const int w = 160, h = 90;
  std::vector<std::uint8_t> rgb(3 * w * h);
  for (int i = 0; i < 3 * w * h; ++i) rgb[i] = std::uint8_t((i * 37) % 251);
  const Camera cam = rigPreset("M1").cameras.front();
  SegmenterInput in{&cam, {rgb.data(), w, h, 3}, {}, {}};
  std::vector<float> mapped(4 * w * h), full(5 * w * h);
  seg->segment(in, ProbabilityImage{mapped.data(), w, h, 4});  // guarded: sums to 1, finite
  direct.segment(in, ProbabilityImage{full.data(), w, h, 5});
  const std::size_t n = std::size_t(w) * h;
  for (std::size_t i = 0; i < n; i += 7) {
    EXPECT_EQ(mapped[0 * n + i], 0.0f);  // Boat
    EXPECT_NEAR(mapped[1 * n + i], full[0 * n + i] + full[2 * n + i] + full[4 * n + i], 1e-5);
    EXPECT_NEAR(mapped[2 * n + i], full[3 * n + i], 1e-6);  // Vessel
    EXPECT_NEAR(mapped[3 * n + i], full[1 * n + i], 1e-6);  // Sky
  }
}

}  // namespace
}  // namespace nbv
