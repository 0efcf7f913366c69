// Segmenter inference speed at the rig's camera size (512 x 288), one thread
// (cv::setNumThreads(1)), on a fixed synthetic RGB image (convolution cost does not depend on
// the content):
//   onnx_segment   the `onnx` plugin's segment(): normalise, OpenCV dnn forward of the shipped
//                  model (plugins/segmenters/onnx/models/shipyard_bisenet.onnx, or
//                  NBV_BENCH_ONNX_MODEL), softmax, class mapping
//   onnx_forward   the forward pass alone (net.setInput + net.forward)
//   oracle         the `oracle` plugin (the baseline: what segmentation costs with no network)
// Ends with `onnx ms/image <x>` and `ratio segment_onnx_vs_oracle <oracle time / onnx time>`.
// `--quick` (or NBV_BENCH_QUICK=1) runs a few iterations only.
#include <benchmark/benchmark.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <filesystem>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "../../plugins/segmenters/onnx/onnx_segmenter.h"
#include "../../plugins/segmenters/oracle/oracle.h"
#include "benchmarks/bench_args.h"
#include "benchmarks/bench_timing.h"
#include "loop/service_kit.h"

namespace nbv {
namespace {

constexpr int kW = 512, kH = 288;

std::string modelPath() {
  if (const char* env = std::getenv("NBV_BENCH_ONNX_MODEL")) return env;
  for (const char* root : {".", "..", "../.."}) {
    const auto p =
        std::filesystem::path(root) / "plugins/segmenters/onnx/models/shipyard_bisenet.onnx";
    if (std::filesystem::exists(p)) return p.string();
  }
  throw std::runtime_error(
      "no shipyard_bisenet.onnx found: set NBV_BENCH_ONNX_MODEL or run from the repository root");
}

struct Setup {
  ClassSet classes = paperClasses();
  Camera camera;
  std::vector<std::uint8_t> rgb, labels;
  std::vector<float> depth, probs;
  std::unique_ptr<OnnxSegmenter> onnx;
  Oracle oracle;
  // Per variant: wall seconds, thread CPU seconds, images. CPU time is shown beside wall time
  // because a shared machine inflates the wall clock of a one-thread forward.
  struct Tally {
    double wall = 0.0, cpu = 0.0;
    int images = 0;
  };
  std::map<std::string, Tally> seconds;

  void prepare() {
    rgb.resize(3 * kW * kH);
    labels.resize(kW * kH);
    depth.assign(kW * kH, 5.0f);
    probs.resize(std::size_t(classes.size()) * kW * kH);
    for (int y = 0; y < kH; ++y)
      for (int x = 0; x < kW; ++x) {
        const int i = y * kW + x;
        rgb[3 * i] = std::uint8_t(x / 2);
        rgb[3 * i + 1] = std::uint8_t(y);
        rgb[3 * i + 2] = std::uint8_t((x * y) % 251);
        labels[i] = std::uint8_t((x / 64 + y / 48) % classes.size());
      }
    Services s;
    s.classes = &classes;
    Params p("segmenter 'onnx'");
    p.set("model", modelPath());
    p.set("threads", "1");
    onnx = std::make_unique<OnnxSegmenter>();
    onnx->configure(p, s);
    oracle.configure(Params(), s);
  }
  SegmenterInput input() const {
    return {
        &camera, {rgb.data(), kW, kH, 3}, {depth.data(), kW, kH, 1}, {labels.data(), kW, kH, 1}};
  }
  ProbabilityImage out() { return {probs.data(), kW, kH, classes.size()}; }
};

Setup& setup() {
  static Setup s;
  return s;
}

using bench_timing::threadCpuSeconds;

template <typename F>
void timed(benchmark::State& state, const char* name, F&& f) {
  auto& total = setup().seconds[name];
  for (auto _ : state) {
    const auto t0 = std::chrono::steady_clock::now();
    const double c0 = threadCpuSeconds();
    f();
    total.cpu += threadCpuSeconds() - c0;
    total.wall += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    ++total.images;
    benchmark::ClobberMemory();
  }
}

void BM_OnnxSegment(benchmark::State& state) {
  Setup& s = setup();
  timed(state, "onnx_segment", [&] { s.onnx->segment(s.input(), s.out()); });
}

void BM_OnnxForward(benchmark::State& state) {
  Setup& s = setup();
  const cv::Mat rgb(kH, kW, CV_8UC3, s.rgb.data());
  timed(state, "onnx_forward", [&] { benchmark::DoNotOptimize(s.onnx->forward(rgb).data); });
}

void BM_Oracle(benchmark::State& state) {
  Setup& s = setup();
  timed(state, "oracle", [&] { s.oracle.segment(s.input(), s.out()); });
}

double msPerImage(const std::string& name, bool cpu = false) {
  const auto& t = setup().seconds[name];
  return t.images ? 1e3 * (cpu ? t.cpu : t.wall) / t.images : 0.0;
}

}  // namespace
}  // namespace nbv

int main(int argc, char** argv) {
  nbv::bench_args::Args args = nbv::bench_args::parse(argc, argv);
  int n = args.argc();
  try {
    nbv::setup().prepare();
  } catch (const std::exception& e) {
    std::fprintf(stderr, "segment_benchmark: %s\n", e.what());
    return 2;
  }
  const int iters = args.quick ? 5 : 40;
  benchmark::RegisterBenchmark("oracle", nbv::BM_Oracle)
      ->Iterations(iters * 4)
      ->Unit(benchmark::kMillisecond);
  benchmark::RegisterBenchmark("onnx_forward", nbv::BM_OnnxForward)
      ->Iterations(iters)
      ->Unit(benchmark::kMillisecond);
  benchmark::RegisterBenchmark("onnx_segment", nbv::BM_OnnxSegment)
      ->Iterations(iters)
      ->Unit(benchmark::kMillisecond);
  benchmark::Initialize(&n, args.argv.data());
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  const double onnx = nbv::msPerImage("onnx_segment"), oracle = nbv::msPerImage("oracle");
  std::printf(
      "onnx ms/image %.2f wall, %.2f cpu (forward alone %.2f wall); oracle ms/image %.3f "
      "wall, %.3f cpu; 512x288, 1 thread\n",
      onnx, nbv::msPerImage("onnx_segment", true), nbv::msPerImage("onnx_forward"), oracle,
      nbv::msPerImage("oracle", true));
  if (onnx > 0) std::printf("ratio segment_onnx_vs_oracle %.4f\n", oracle / onnx);
  return 0;
}
