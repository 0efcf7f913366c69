// segmenter `oracle` — ground truth with a configurable confidence: the stand-in for a perfect
// semantic segmentation network (the paper's BiSeNet, sec. 4) that feeds eqs. 8-10.
//
// A pixel whose ground-truth label l is a class of the run gets p_l = confidence and
// (1 - confidence) / (K - 1) for each other class; a pixel without a valid label (kNoLabel, or an
// id outside the class list) gets the uniform distribution, so it moves no class log-odds.
//
// Parameters:
//   confidence  0.9  probability given to the ground-truth class, in [1/K, 1]
// The class lives in this header so that tests and benchmarks can use it without loading the
// plugin; the plugin library is the one-line registration in the .cpp.
#pragma once

#include <nbv/segmenter.h>

#include <stdexcept>
#include <string>

namespace nbv {

class Oracle : public Segmenter {
 public:
  void configure(const Params& params, const Services& services) override {
    confidence_ =
        params.get("confidence", 0.9, "probability of the ground-truth class, in [1/K, 1]");
    const int k = services.classes ? services.classes->size() : 0;
    if (k > 0 && !(confidence_ >= 1.0 / k && confidence_ <= 1.0))
      throw ParamError(params.where("confidence") + ": " + params.context() +
                       ": key 'confidence': must be in [1/K, 1] = [" + std::to_string(1.0 / k) +
                       ", 1] for K = " + std::to_string(k) + " classes, got " +
                       std::to_string(confidence_));
    if (k == 0 && !(confidence_ > 0.0 && confidence_ <= 1.0))
      throw ParamError(params.where("confidence") + ": " + params.context() +
                       ": key 'confidence': must be in (0, 1], got " + std::to_string(confidence_));
  }

  void segment(const SegmenterInput& input, ProbabilityImage out) override {
    const int k = out.num_classes;
    if (k <= 0) throw std::invalid_argument("oracle: the output has no classes");
    if (!input.labels.data)
      throw std::invalid_argument("oracle: needs the ground-truth label image, got none");
    if (input.labels.width != out.width || input.labels.height != out.height)
      throw std::invalid_argument("oracle: label image is " + std::to_string(input.labels.width) +
                                  "x" + std::to_string(input.labels.height) +
                                  " but the output is " + std::to_string(out.width) + "x" +
                                  std::to_string(out.height));
    // With one class there is nothing to be unsure about.
    const float hit = k == 1 ? 1.0f : float(confidence_);
    const float rest = k == 1 ? 0.0f : float((1.0 - confidence_) / (k - 1));
    const float uniform = 1.0f / float(k);
    for (int y = 0; y < out.height; ++y) {
      for (int x = 0; x < out.width; ++x) {
        const int label = input.labels.at(x, y);
        const std::size_t pixel = std::size_t(y) * out.width + x;
        const bool valid = label < k;  // kNoLabel (255) is never a class index
        for (int c = 0; c < k; ++c)
          out.plane(c)[pixel] = !valid ? uniform : (c == label ? hit : rest);
      }
    }
  }

  bool usesGroundTruth() const override { return true; }

 private:
  double confidence_ = 0.9;
};

}  // namespace nbv
