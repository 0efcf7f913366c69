// nbv-bench segeval CONFIG --data DIR [--out DIR2] [--set key=value]... [--threads N]
// Runs the run config's segmenter plugin over every image of a dataset folder and scores the
// argmax against the ground-truth labels: per class eq. 19 (pixel accuracy), recall and IoU;
// overall, mean and frequency-weighted accuracy and mean IoU (Table 1). Sky pixels are scored as
// a class like any other. Dataset classes are matched to the run's (the scene's) by name; a
// dataset class the run lacks is bad input. Pixels labelled 255 (no label) are not scored.
// With --out: segeval.json, confusion.csv (pixel counts, rows = true class) and confusion.png.
// Images run in parallel (TBB), one plugin instance per thread; the counts do not depend on the
// thread count.
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <atomic>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <mutex>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "app/commands.h"
#include "app/dataset_reader.h"
#include "app/plugin_dirs.h"
#include "loop/console_logger.h"
#include "loop/run_config.h"
#include "loop/service_kit.h"
#include "metrics/atomic_file.h"
#include "metrics/json_file.h"
#include "metrics/segmentation_metrics.h"
#include "plugin/guarded_plugins.h"
#include "scene/scene.h"

namespace nbv::cli {
namespace {

namespace fs = std::filesystem;

struct SegevalArgs {
  std::string config;
  std::string data;
  std::string out;
  std::vector<std::string> sets;
  int threads = 0;
};

// Dataset class id -> run class id; throws ConfigError for a class the run lacks.
std::vector<std::uint8_t> classMap(const DatasetInfo& data, const ClassSet& run,
                                   const std::string& scene) {
  std::vector<std::uint8_t> map(256, kNoLabel);
  for (std::size_t i = 0; i < data.classes.size(); ++i) {
    const int r = run.find(data.classes[i]);
    if (r < 0) {
      std::string names;
      for (const auto& n : run.names) names += (names.empty() ? "" : ", ") + n;
      throw ConfigError(data.dir + "/dataset.json: class '" + data.classes[i] +
                        "' is not a class of the run (scene " + scene + ": " + names + ")");
    }
    map[i] = std::uint8_t(r);
  }
  return map;
}

Camera cameraFor(const Rig& rig, const std::string& name, int width, int height) {
  Camera cam = rig.cameras.empty() ? Camera{} : rig.cameras.front();
  for (const auto& c : rig.cameras)
    if (c.name == name) cam = c;
  if (!name.empty()) cam.name = name;
  // Intrinsics scale with the image so a dataset of another size still gets a sensible camera.
  const double sx = double(width) / cam.intrinsics.width,
               sy = double(height) / cam.intrinsics.height;
  cam.intrinsics.fx *= sx;
  cam.intrinsics.cx *= sx;
  cam.intrinsics.fy *= sy;
  cam.intrinsics.cy *= sy;
  cam.intrinsics.width = width;
  cam.intrinsics.height = height;
  return cam;
}

nlohmann::json number(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(); }

// Row-normalised heat map (white 0 -> dark blue 1) with the percentage in each cell.
void writeHeatMap(const std::string& path, const ConfusionMatrix& m, const ClassSet& classes) {
  const int k = m.size(), cell = 84, left = 130, top = 40;
  cv::Mat img(top + k * cell + 30, left + k * cell + 10, CV_8UC3, cv::Scalar(255, 255, 255));
  const auto font = cv::FONT_HERSHEY_SIMPLEX;
  cv::putText(img, "true \\ predicted (row %)", {6, 24}, font, 0.5, {0, 0, 0}, 1, cv::LINE_AA);
  for (int i = 0; i < k; ++i) {
    const double row = double(m.truthCount(i));
    cv::putText(img, classes.names[i], {6, top + i * cell + cell / 2 + 5}, font, 0.45, {0, 0, 0}, 1,
                cv::LINE_AA);
    cv::putText(img, classes.names[i].substr(0, 11), {left + i * cell + 4, top + k * cell + 20},
                font, 0.4, {0, 0, 0}, 1, cv::LINE_AA);
    for (int j = 0; j < k; ++j) {
      const double f = row > 0 ? double(m.at(i, j)) / row : 0.0;
      const cv::Scalar colour(255 - 120 * f, 255 - 200 * f, 255 - 235 * f);  // BGR
      const cv::Rect r(left + j * cell, top + i * cell, cell - 2, cell - 2);
      cv::rectangle(img, r, colour, cv::FILLED);
      char text[16];
      std::snprintf(text, sizeof(text), row > 0 ? "%.1f" : "-", 100.0 * f);
      const cv::Scalar ink = f > 0.5 ? cv::Scalar(255, 255, 255) : cv::Scalar(0, 0, 0);
      cv::putText(img, text, {r.x + 18, r.y + cell / 2 + 5}, font, 0.5, ink, 1, cv::LINE_AA);
    }
  }
  writeFileAtomicallyVia(path, [&](const std::string& tmp) {
    if (!cv::imwrite(tmp + ".png", img)) throw std::runtime_error(path + ": cannot write PNG");
    fs::rename(tmp + ".png", tmp);
  });
}

void writeOutputs(const std::string& dir, const SegevalArgs& a, const RunConfig& config,
                  const DatasetInfo& data, const ClassSet& classes, const ConfusionMatrix& m,
                  const SegmentationScores& s) {
  fs::create_directories(dir);
  nlohmann::json per_class = nlohmann::json::array();
  for (int i = 0; i < classes.size(); ++i) {
    const ClassScores& c = s.classes[i];
    per_class.push_back({{"name", classes.names[i]},
                         {"pixels", m.truthCount(i)},
                         {"predicted", m.predictedCount(i)},
                         {"tp", c.tp},
                         {"fp", c.fp},
                         {"fn", c.fn},
                         {"tn", c.tn},
                         {"pixel_accuracy", number(c.pixel_accuracy)},
                         {"recall", number(c.recall)},
                         {"precision", number(c.precision)},
                         {"iou", number(c.iou)}});
  }
  nlohmann::json counts = nlohmann::json::array();
  for (int i = 0; i < m.size(); ++i) {
    nlohmann::json row = nlohmann::json::array();
    for (int j = 0; j < m.size(); ++j) row.push_back(m.at(i, j));
    counts.push_back(row);
  }
  nlohmann::json out = {
      {"format", "nbv-segeval/1"},
      {"config", a.config},
      {"data", a.data},
      {"dataset_style", data.style},
      {"segmenter",
       {{"type", config.segmenter.type}, {"params", yamlToJson(config.resolved["segmenter"])}}},
      {"images", data.images.size()},
      {"pixels", s.pixels},
      {"overall_accuracy", number(s.overall_accuracy)},
      {"mean_accuracy", number(s.mean_accuracy)},
      {"frequency_weighted_accuracy", number(s.frequency_weighted_accuracy)},
      {"mean_iou", number(s.mean_iou)},
      {"classes", per_class},
      {"confusion", counts},
      {"notes",
       "rows = true class, columns = argmax prediction; pixel_accuracy is eq. 19 (TP+TN)/N; "
       "frequency_weighted_accuracy is the frequency-weighted IoU (Table 1's FreqW Acc); sky "
       "pixels are scored as a class like the others; pixels labelled 255 are not scored"}};
  writeJson((fs::path(dir) / "segeval.json").string(), out);
  writeFileAtomically((fs::path(dir) / "confusion.csv").string(), [&](std::ostream& f) {
    f << "true\\predicted";
    for (const auto& n : classes.names) f << "," << n;
    f << "\n";
    for (int i = 0; i < m.size(); ++i) {
      f << classes.names[i];
      for (int j = 0; j < m.size(); ++j) f << "," << m.at(i, j);
      f << "\n";
    }
  });
  writeHeatMap((fs::path(dir) / "confusion.png").string(), m, classes);
}

void printTable(const ClassSet& classes, const ConfusionMatrix& m, const SegmentationScores& s,
                std::size_t images) {
  auto pct = [](double v) {
    char b[16];
    if (std::isfinite(v))
      std::snprintf(b, sizeof(b), "%.2f", 100.0 * v);
    else
      std::snprintf(b, sizeof(b), "-");
    return std::string(b);
  };
  std::printf("%-14s %12s %9s %9s %9s\n", "class", "pixels", "eq19 %", "recall %", "IoU %");
  for (int i = 0; i < classes.size(); ++i)
    std::printf("%-14s %12llu %9s %9s %9s\n", classes.names[i].c_str(),
                static_cast<unsigned long long>(m.truthCount(i)),
                pct(s.classes[i].pixel_accuracy).c_str(), pct(s.classes[i].recall).c_str(),
                pct(s.classes[i].iou).c_str());
  std::printf("images %zu, pixels %llu (sky is scored as a class)\n", images,
              static_cast<unsigned long long>(s.pixels));
  std::printf("overall acc %s  mean acc %s  freqW acc (fw IoU) %s  mean IoU %s\n",
              pct(s.overall_accuracy).c_str(), pct(s.mean_accuracy).c_str(),
              pct(s.frequency_weighted_accuracy).c_str(), pct(s.mean_iou).c_str());
}

int segevalCommand(const SegevalArgs& a, const Common& common) {
  const RunConfig config = loadRunConfig(a.config, parseOverrides(a.sets));
  const SceneDescription scene = loadScene(config.scene_path);
  const ClassSet& classes = scene.classes;
  const DatasetInfo data = readDatasetInfo(a.data);
  const std::vector<std::uint8_t> to_run = classMap(data, classes, config.scene_path);
  const PluginRegistry registry = loadRegistry(common.plugin_dirs, common.quiet);
  if (a.threads < 0) throw ConfigError("--threads must be >= 0 (0 = all cores)");

  tbb::task_arena arena(a.threads > 0 ? a.threads : tbb::task_arena::automatic);
  const int slots = arena.max_concurrency();
  ConsoleLogger logger(common.quiet ? LogLevel::kWarning : LogLevel::kInfo);
  ServiceKit kit(classes, scene.workspace, config.rig, nullptr, config.map_resolution);
  Services services = kit.services(deriveSeed(config.seed, "segmenter"));
  services.logger = &logger;
  // One instance per arena slot, configured here, serially: configure() may touch process-wide
  // settings (the onnx plugin's cv::setNumThreads).
  std::vector<std::unique_ptr<GuardedSegmenter>> segmenters;
  for (int i = 0; i < slots; ++i) {
    segmenters.push_back(createSegmenter(registry, config.segmenter.type));
    Params params = config.segmenter.params;
    segmenters.back()->configure(params, services);
  }
  const int k = classes.size();
  std::vector<ConfusionMatrix> partial(slots, ConfusionMatrix(k));
  std::atomic<std::size_t> done{0};
  std::mutex progress;
  const std::size_t n = data.images.size();
  arena.execute([&] {
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 1), [&](const auto& range) {
      const int slot = tbb::this_task_arena::current_thread_index();
      std::vector<float> probs;
      std::vector<std::uint8_t> labels;
      for (std::size_t i = range.begin(); i != range.end(); ++i) {
        const DatasetImage img = readDatasetImage(data, i);
        const int w = data.width, h = data.height;
        labels.resize(std::size_t(w) * h);
        for (int y = 0; y < h; ++y)
          for (int x = 0; x < w; ++x)
            labels[std::size_t(y) * w + x] = to_run[img.labels.at<std::uint8_t>(y, x)];
        std::vector<float> depth(std::size_t(w) * h, 0.0f);
        if (!img.depth.empty())
          for (int y = 0; y < h; ++y)
            for (int x = 0; x < w; ++x) depth[std::size_t(y) * w + x] = img.depth.at<float>(y, x);
        const Camera cam = cameraFor(config.rig, data.cameras[i], w, h);
        SegmenterInput in{&cam,
                          {img.rgb.ptr<std::uint8_t>(), w, h, 3},
                          {depth.data(), w, h, 1},
                          {labels.data(), w, h, 1}};
        probs.assign(std::size_t(k) * w * h, 0.0f);
        segmenters[slot]->segment(in, ProbabilityImage{probs.data(), w, h, k});
        const std::size_t plane = std::size_t(w) * h;
        for (std::size_t p = 0; p < plane; ++p) {
          if (labels[p] == kNoLabel) continue;
          int best = 0;
          for (int c = 1; c < k; ++c)
            if (probs[c * plane + p] > probs[best * plane + p]) best = c;
          partial[slot].add(labels[p], best);
        }
        const std::size_t count = ++done;
        if (!common.quiet && (count % 50 == 0 || count == n)) {
          std::lock_guard<std::mutex> lock(progress);
          std::fprintf(stderr, "[info] segeval %zu/%zu images\n", count, n);
        }
      }
    });
  });
  ConfusionMatrix total(k);
  for (const auto& p : partial) total.merge(p);
  const SegmentationScores scores = scoreConfusion(total);
  printTable(classes, total, scores, n);
  if (!a.out.empty()) {
    writeOutputs(a.out, a, config, data, classes, total, scores);
    std::printf("report: %s\n", a.out.c_str());
  }
  return 0;
}

}  // namespace

Action addSegevalCommand(CLI::App& app, Common& common) {
  auto args = std::make_shared<SegevalArgs>();
  CLI::App* sub = app.add_subcommand("segeval", "score a segmenter plugin on a dataset folder");
  sub->add_option("config", args->config, "run configuration YAML (its segmenter section is used)")
      ->required()
      ->type_name("CONFIG");
  sub->add_option("--data", args->data, "dataset folder (written by nbv-bench dataset)")
      ->required()
      ->type_name("DIR");
  sub->add_option("--out", args->out, "write segeval.json, confusion.csv, confusion.png here")
      ->type_name("DIR");
  sub->add_option("--set", args->sets, "override a config key, e.g. --set segmenter.type=onnx")
      ->type_name("KEY=VALUE");
  sub->add_option("--threads", args->threads, "worker threads (0 = all cores)")->type_name("N");
  return [args, &common] { return segevalCommand(*args, common); };
}

}  // namespace nbv::cli
