// segmenter `onnx` — any semantic segmentation network exported to ONNX, run on the CPU with
// OpenCV's dnn module (OpenCV 4.6: readNetFromONNX, DNN_BACKEND_OPENCV, DNN_TARGET_CPU). The
// shipped model is our BiSeNet-style network (the paper's sec. 4.1) trained on shipyard renders;
// its per-pixel softmax feeds the map's class fusion (eqs. 8-10).
//
// Per image: the RGB image is resized to the network input (bilinear) when the camera differs,
// normalised as (x / 255 - mean) / std per channel in `channel_order`, run through the net; the
// logits (1 x K_model x h x w) are resized back to the camera size (`resize`), turned into
// probabilities by a softmax over the model's classes, then mapped onto the run's classes by name:
// a model class the run lacks adds its probability to the run's pivot class (the map's "anything
// else"); a run class the model lacks gets probability 0.
//
// Parameters (defaults come from the model's sidecar MODEL.json when it exists):
//   model          shipped:shipyard_bisenet  "shipped:NAME" = NAME.onnx in the plugin's shipped
//                  model folder (onnx_models/ next to the plugin library); an absolute path; or a
//                  path relative to the folder of the YAML file that set it (the current folder
//                  for --set)
//   classes        sidecar "classes"  the model's class names, index = logit channel
//   width, height  sidecar "input" (else 512 x 288)  network input size
//   mean, std      sidecar (else 0, 1)  per-channel normalisation of x / 255
//   channel_order  sidecar (else RGB)   RGB or BGR: the order the network expects
//   resize         bilinear            how logits return to the camera size: bilinear or nearest
//   threads        1                   cv::setNumThreads() (process-wide; 0 = OpenCV's default)
//
// The class lives in this header so tests and benchmarks can use it without loading the plugin;
// they pass the shipped-model folder to the constructor (the plugin finds its own).
#pragma once

#include <nbv/segmenter.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <opencv2/core.hpp>
#include <opencv2/dnn.hpp>
#include <opencv2/imgproc.hpp>
#include <stdexcept>
#include <string>
#include <vector>

namespace nbv {

class OnnxSegmenter : public Segmenter {
 public:
  explicit OnnxSegmenter(std::string shipped_dir = {}) : shipped_dir_(std::move(shipped_dir)) {}

  void configure(const Params& params, const Services& services) override {
    if (!services.classes || services.classes->size() == 0)
      throw ParamError(params.context() + ": needs the run's class list, got none");
    const std::string model =
        params.get("model", "shipped:shipyard_bisenet",
                   "ONNX file: shipped:NAME, an absolute path, or relative to the config's folder");
    model_path_ = resolveModel(params, model);
    const Sidecar side = readSidecar(params, model_path_);

    model_classes_ = params.get<std::vector<std::string>>(
        "classes", side.classes, "the model's class names, index = logit channel");
    if (model_classes_.empty())
      fail(params, "classes",
           "no class list: give 'classes' or put a sidecar " + sidecarPath(model_path_).string() +
               " with \"classes\"");
    width_ = params.get("width", side.width, "network input width (px)");
    height_ = params.get("height", side.height, "network input height (px)");
    if (width_ <= 0) fail(params, "width", "must be > 0, got " + std::to_string(width_));
    if (height_ <= 0) fail(params, "height", "must be > 0, got " + std::to_string(height_));
    mean_ = params.get<std::vector<double>>("mean", side.mean, "per-channel mean of x / 255");
    std_ = params.get<std::vector<double>>("std", side.std, "per-channel std of x / 255");
    if (mean_.size() != 3)
      fail(params, "mean", "expected 3 numbers, got " + std::to_string(mean_.size()));
    if (std_.size() != 3)
      fail(params, "std", "expected 3 numbers, got " + std::to_string(std_.size()));
    for (double s : std_)
      if (!(s > 0.0)) fail(params, "std", "entries must be > 0, got " + std::to_string(s));
    const std::string order =
        params.get("channel_order", side.channel_order.c_str(), "RGB or BGR: the network's input");
    if (order != "RGB" && order != "BGR")
      fail(params, "channel_order", "expected RGB or BGR, got '" + order + "'");
    bgr_ = order == "BGR";
    const std::string resize =
        params.get("resize", "bilinear", "logits to camera size: bilinear or nearest");
    if (resize != "bilinear" && resize != "nearest")
      fail(params, "resize", "expected bilinear or nearest, got '" + resize + "'");
    interpolation_ = resize == "nearest" ? cv::INTER_NEAREST : cv::INTER_LINEAR;
    const int threads = params.get("threads", 1, "cv::setNumThreads (process-wide); 0 = default");
    if (threads < 0) fail(params, "threads", "must be >= 0, got " + std::to_string(threads));
    cv::setNumThreads(threads == 0 ? -1 : threads);

    const ClassSet& run = *services.classes;
    to_run_.assign(model_classes_.size(), run.pivot);
    for (std::size_t m = 0; m < model_classes_.size(); ++m) {
      const int r = run.find(model_classes_[m]);
      if (r >= 0) to_run_[m] = r;
    }
    run_classes_ = run.size();

    try {
      net_ = cv::dnn::readNetFromONNX(model_path_.string());
    } catch (const cv::Exception& e) {
      fail(params, "model", "OpenCV cannot read " + model_path_.string() + ": " + oneLine(e));
    }
    if (net_.empty())
      fail(params, "model", "OpenCV read an empty network from " + model_path_.string());
    net_.setPreferableBackend(cv::dnn::DNN_BACKEND_OPENCV);
    net_.setPreferableTarget(cv::dnn::DNN_TARGET_CPU);
    checkShape(params);
  }

  void segment(const SegmenterInput& input, ProbabilityImage out) override {
    if (out.num_classes != run_classes_)
      throw std::invalid_argument("onnx: configured for " + std::to_string(run_classes_) +
                                  " classes, the output has " + std::to_string(out.num_classes));
    if (!input.rgb.data || input.rgb.channels != 3)
      throw std::invalid_argument("onnx: needs a 3-channel RGB image");
    if (input.rgb.width != out.width || input.rgb.height != out.height)
      throw std::invalid_argument("onnx: RGB image is " + std::to_string(input.rgb.width) + "x" +
                                  std::to_string(input.rgb.height) + " but the output is " +
                                  std::to_string(out.width) + "x" + std::to_string(out.height));
    const cv::Mat rgb(input.rgb.height, input.rgb.width, CV_8UC3,
                      const_cast<std::uint8_t*>(input.rgb.data));
    const cv::Mat logits = forward(rgb);
    writeProbabilities(logits, out);
  }

  bool usesGroundTruth() const override { return false; }

  // Raw network output (1 x K_model x h x w) for an RGB image (any size; resized to the input).
  cv::Mat forward(const cv::Mat& rgb) {
    cv::Mat sized = rgb;
    if (rgb.cols != width_ || rgb.rows != height_)
      cv::resize(rgb, sized, cv::Size(width_, height_), 0, 0, cv::INTER_LINEAR);
    const int dims[4] = {1, 3, height_, width_};
    blob_.create(4, dims, CV_32F);
    const std::size_t plane = std::size_t(width_) * height_;
    float* dst = blob_.ptr<float>();
    for (int c = 0; c < 3; ++c) {
      const int src_c = bgr_ ? 2 - c : c;
      const float scale = float(1.0 / (255.0 * std_[c]));
      const float shift = float(-mean_[c] / std_[c]);
      float* p = dst + c * plane;
      for (int y = 0; y < height_; ++y) {
        const std::uint8_t* row = sized.ptr<std::uint8_t>(y);
        for (int x = 0; x < width_; ++x)
          p[std::size_t(y) * width_ + x] = row[3 * x + src_c] * scale + shift;
      }
    }
    return forwardBlob(blob_);
  }

  // Forward of an already normalised 1 x 3 x height x width blob.
  cv::Mat forwardBlob(const cv::Mat& blob) {
    net_.setInput(blob);
    return net_.forward().clone();
  }

  const std::vector<std::string>& modelClasses() const { return model_classes_; }
  const std::filesystem::path& modelPath() const { return model_path_; }
  int inputWidth() const { return width_; }
  int inputHeight() const { return height_; }

 private:
  struct Sidecar {
    std::vector<std::string> classes;
    int width = 512, height = 288;
    std::vector<double> mean{0.0, 0.0, 0.0}, std{1.0, 1.0, 1.0};
    std::string channel_order = "RGB";
  };

  [[noreturn]] static void fail(const Params& params, const std::string& key,
                                const std::string& what) {
    // A key the config did not give has no file location; the context alone names the plugin.
    const std::string at = params.has(key) ? params.where(key) + ": " : "";
    throw ParamError(at + params.context() + ": key '" + key + "': " + what);
  }

  static std::string oneLine(const cv::Exception& e) {
    std::string s = e.err.empty() ? std::string(e.what()) : e.err;
    std::replace(s.begin(), s.end(), '\n', ' ');
    return s;
  }

  static std::filesystem::path sidecarPath(const std::filesystem::path& model) {
    return std::filesystem::path(model).replace_extension(".json");
  }

  std::filesystem::path resolveModel(const Params& params, const std::string& model) const {
    namespace fs = std::filesystem;
    fs::path path;
    if (model.rfind("shipped:", 0) == 0) {
      const std::string name = model.substr(8);
      if (shipped_dir_.empty())
        fail(params, "model", "'" + model + "': this build knows no shipped model folder");
      path = fs::path(shipped_dir_) / (name + ".onnx");
      if (!fs::is_regular_file(path)) {
        std::string have;
        std::error_code ec;
        for (const auto& f : fs::directory_iterator(shipped_dir_, ec))
          if (f.path().extension() == ".onnx")
            have += (have.empty() ? "shipped:" : ", shipped:") + f.path().stem().string();
        fail(params, "model",
             "no shipped model '" + name + "' (" + path.string() +
                 "); available: " + (have.empty() ? "(none)" : have));
      }
      return path;
    }
    path = model;
    if (path.is_relative()) path = configFolder(params.where("model")) / path;
    if (!fs::is_regular_file(path)) fail(params, "model", "no such ONNX file: " + path.string());
    return path;
  }

  // "dir/run.yaml:12" -> dir; anything else (--set, code) -> the current folder.
  static std::filesystem::path configFolder(const std::string& where) {
    std::string file = where;
    const auto colon = file.rfind(':');
    if (colon != std::string::npos &&
        file.find_first_not_of("0123456789", colon + 1) == std::string::npos)
      file = file.substr(0, colon);
    std::error_code ec;
    if (std::filesystem::is_regular_file(file, ec))
      return std::filesystem::path(file).parent_path();
    return {};
  }

  static Sidecar readSidecar(const Params& params, const std::filesystem::path& model) {
    Sidecar s;
    const auto path = sidecarPath(model);
    if (!std::filesystem::is_regular_file(path)) return s;
    try {
      cv::FileStorage fs(path.string(), cv::FileStorage::READ | cv::FileStorage::FORMAT_JSON);
      if (!fs.isOpened()) fail(params, "model", "cannot open the sidecar " + path.string());
      for (const auto& n : fs["classes"]) s.classes.push_back(std::string(n));
      const cv::FileNode input = fs["input"];
      if (input.isSeq() && input.size() == 4) {
        s.height = int(input[2]);
        s.width = int(input[3]);
      }
      auto triple = [&](const char* key, std::vector<double>& out) {
        const cv::FileNode n = fs[key];
        if (!n.isSeq()) return;
        out.clear();
        for (const auto& v : n) out.push_back(double(v));
      };
      triple("mean", s.mean);
      triple("std", s.std);
      if (fs["channel_order"].isString()) s.channel_order = std::string(fs["channel_order"]);
    } catch (const cv::Exception& e) {
      fail(params, "model", "cannot read the sidecar " + path.string() + ": " + oneLine(e));
    }
    return s;
  }

  // One forward on a zero image: a model whose input or output does not fit the configuration
  // fails here, at configure time, with the key to fix.
  void checkShape(const Params& params) {
    const int dims[4] = {1, 3, height_, width_};
    cv::Mat zero(4, dims, CV_32F, cv::Scalar(0));
    cv::Mat out;
    try {
      out = forwardBlob(zero);
    } catch (const cv::Exception& e) {
      fail(params, "width",
           "the network does not run on a 1x3x" + std::to_string(height_) + "x" +
               std::to_string(width_) +
               " input (check width, height and the model's input): " + oneLine(e));
    }
    if (out.dims != 4 || out.size[0] != 1)
      fail(params, "model",
           "output must be 1 x K x h x w logits, got a " + std::to_string(out.dims) + "-d tensor");
    if (out.size[1] != int(model_classes_.size()))
      fail(params, "classes",
           "the model outputs " + std::to_string(out.size[1]) + " channels but " +
               std::to_string(model_classes_.size()) + " classes are listed");
  }

  void writeProbabilities(const cv::Mat& logits, ProbabilityImage out) {
    const int km = logits.size[1], h = logits.size[2], w = logits.size[3];
    const std::size_t n = std::size_t(out.width) * out.height;
    planes_.resize(km);
    for (int m = 0; m < km; ++m) {
      const cv::Mat plane(h, w, CV_32F, const_cast<float*>(logits.ptr<float>(0, m)));
      if (h == out.height && w == out.width)
        planes_[m] = plane;
      else
        cv::resize(plane, planes_[m], cv::Size(out.width, out.height), 0, 0, interpolation_);
    }
    for (int k = 0; k < out.num_classes; ++k) std::fill(out.plane(k), out.plane(k) + n, 0.0f);
    std::vector<const float*> src(km);
    for (int m = 0; m < km; ++m) src[m] = planes_[m].ptr<float>();
    std::vector<float> e(km);
    for (std::size_t i = 0; i < n; ++i) {
      float top = src[0][i];
      for (int m = 1; m < km; ++m) top = std::max(top, src[m][i]);
      float sum = 0.0f;
      for (int m = 0; m < km; ++m) sum += e[m] = std::exp(src[m][i] - top);
      const float inv = 1.0f / sum;
      for (int m = 0; m < km; ++m) out.plane(to_run_[m])[i] += e[m] * inv;
    }
  }

  std::string shipped_dir_;
  std::filesystem::path model_path_;
  std::vector<std::string> model_classes_;
  std::vector<int> to_run_;  // model channel -> run class
  int run_classes_ = 0;
  int width_ = 512, height_ = 288;
  std::vector<double> mean_, std_;
  bool bgr_ = false;
  int interpolation_ = cv::INTER_LINEAR;
  cv::dnn::Net net_;
  cv::Mat blob_;
  std::vector<cv::Mat> planes_;
};

}  // namespace nbv
