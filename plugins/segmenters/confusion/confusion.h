// segmenter `confusion` — a segmenter of known accuracy: each pixel's label is drawn from the row
// of its ground-truth class in a row-stochastic confusion matrix C (rows = true class, columns =
// predicted class, in the run's class order). It stands in for a trained network (the paper's
// BiSeNet, sec. 4.1, Fig. 4) whose confusion matrix is known exactly, so the effect of
// segmentation errors on the map (eqs. 8-10) can be studied in isolation.
//
// Output: a pixel whose drawn label is j gets q_i = C[i][j] / sum_i' C[i'][j], the posterior of
// the true class given the observation j under a uniform prior (column j of C, normalised). With
// that output the map's log-odds fusion against the pivot class (eqs. 8-10) is the exact Bayes
// filter of this noise model. Emitting the row of the true class instead would hand the map the
// ground truth whatever label was drawn. When C[j][j] is the largest entry of its column (any
// diagonally dominant matrix), argmax q = j, so `nbv-bench segeval` measures C itself; configure()
// warns for columns where that fails. Pixels without a label (kNoLabel or an id outside the class
// list) get the uniform distribution, like the oracle.
//
// Randomness: one nbv::Rng per segment() call, seeded from the plugin's seed and a hash of the
// input images and camera name, so results do not depend on which instance or thread gets which
// image, nor on call order.
//
// Parameters:
//   accuracy  0.9  used for every row the config does not give: C[i][i] = accuracy, the rest
//                  (1 - accuracy) / (K - 1)
//   matrix    []   the whole matrix, K*K numbers row-major (rows = true class), or
//   matrix.<class> [K numbers]  one row by class name, e.g. matrix: {Vessel: [...], Floor: [...]}
//   Rows must be non-negative and sum to 1 within 1e-6.
#pragma once

#include <nbv/segmenter.h>

#include <cmath>
#include <cstring>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

namespace nbv {

class ConfusionSegmenter : public Segmenter {
 public:
  void configure(const Params& params, const Services& services) override {
    if (!services.classes || services.classes->size() == 0)
      throw ParamError(params.context() + ": needs the run's class list, got none");
    const ClassSet& classes = *services.classes;
    const int k = classes.size();
    k_ = k;
    const double accuracy = params.get(
        "accuracy", 0.9, "C[i][i] for rows the matrix does not give; the rest split evenly");
    if (!(accuracy >= 0.0 && accuracy <= 1.0))
      fail(params, "accuracy", "must be in [0, 1], got " + std::to_string(accuracy));
    const auto flat = params.get<std::vector<double>>(
        "matrix", {}, "K*K row-stochastic confusion matrix, rows = true class (or matrix.<class>)");
    const auto rows = params.childKeys("matrix");
    if (!flat.empty() && !rows.empty())
      fail(params, "matrix", "give either the whole matrix or rows by class name, not both");

    matrix_.assign(std::size_t(k) * k, k == 1 ? 1.0 : (1.0 - accuracy) / (k - 1));
    for (int i = 0; i < k; ++i) matrix_[std::size_t(i) * k + i] = accuracy;
    if (k == 1) matrix_[0] = 1.0;
    if (!flat.empty()) {
      if (flat.size() != std::size_t(k) * k)
        fail(params, "matrix",
             "expected K*K = " + std::to_string(k * k) + " numbers for K = " + std::to_string(k) +
                 " classes (" + classList(classes) + "), got " + std::to_string(flat.size()));
      matrix_ = flat;
    }
    for (const auto& name : rows) {
      const std::string key = "matrix." + name;
      const int i = classes.find(name);
      if (i < 0)
        fail(params, key, "no class '" + name + "' in the run; classes: " + classList(classes));
      const auto row = params.get<std::vector<double>>(key, {}, "confusion row of this class");
      if (row.size() != std::size_t(k))
        fail(params, key,
             "expected K = " + std::to_string(k) + " numbers (" + classList(classes) + "), got " +
                 std::to_string(row.size()));
      std::copy(row.begin(), row.end(), matrix_.begin() + std::size_t(i) * k);
    }
    for (int i = 0; i < k; ++i) {
      const std::string key = rows.empty() ? "matrix" : "matrix." + classes.names[i];
      double sum = 0.0;
      for (int j = 0; j < k; ++j) {
        const double c = matrix_[std::size_t(i) * k + j];
        if (!(std::isfinite(c) && c >= 0.0))
          fail(params, key,
               "row " + std::to_string(i) + " (" + classes.names[i] + ") column " +
                   std::to_string(j) + " is " + std::to_string(c) + "; entries must be >= 0");
        sum += c;
      }
      if (std::abs(sum - 1.0) > 1e-6) {
        std::ostringstream s;
        s.precision(10);
        s << "row " << i << " (" << classes.names[i] << ") sums to " << sum
          << "; each row must sum to 1 within 1e-6 (row-stochastic)";
        fail(params, key, s.str());
      }
    }
    buildTables(classes, services.logger);
    seed_ = services.seed;
  }

  void segment(const SegmenterInput& input, ProbabilityImage out) override {
    const int k = out.num_classes;
    if (k != k_)
      throw std::invalid_argument("confusion: configured for " + std::to_string(k_) +
                                  " classes, the output has " + std::to_string(k));
    if (!input.labels.data)
      throw std::invalid_argument("confusion: needs the ground-truth label image, got none");
    if (input.labels.width != out.width || input.labels.height != out.height)
      throw std::invalid_argument("confusion: label image is " +
                                  std::to_string(input.labels.width) + "x" +
                                  std::to_string(input.labels.height) + " but the output is " +
                                  std::to_string(out.width) + "x" + std::to_string(out.height));
    Rng rng(callSeed(input));
    const float uniform = 1.0f / float(k);
    for (int y = 0; y < out.height; ++y) {
      for (int x = 0; x < out.width; ++x) {
        const int label = input.labels.at(x, y);
        const std::size_t pixel = std::size_t(y) * out.width + x;
        if (label >= k) {
          for (int c = 0; c < k; ++c) out.plane(c)[pixel] = uniform;
          continue;
        }
        const int j = sample(label, rng.uniform());
        const float* q = &posterior_[std::size_t(j) * k];
        for (int c = 0; c < k; ++c) out.plane(c)[pixel] = q[c];
      }
    }
  }

  bool usesGroundTruth() const override { return true; }

  // The configured matrix, row-major (rows = true class); for tests.
  const std::vector<double>& matrix() const { return matrix_; }

 private:
  [[noreturn]] static void fail(const Params& params, const std::string& key,
                                const std::string& what) {
    // A key the config did not give has no file location; the context alone names the plugin.
    const std::string at = params.has(key) ? params.where(key) + ": " : "";
    throw ParamError(at + params.context() + ": key '" + key + "': " + what);
  }

  static std::string classList(const ClassSet& classes) {
    std::string s;
    for (const auto& n : classes.names) s += (s.empty() ? "" : ", ") + n;
    return s;
  }

  void buildTables(const ClassSet& classes, Logger* logger) {
    const int k = k_;
    cumulative_.assign(matrix_.size(), 0.0);
    last_nonzero_.assign(k, 0);
    for (int i = 0; i < k; ++i) {
      double acc = 0.0;
      for (int j = 0; j < k; ++j) {
        acc += matrix_[std::size_t(i) * k + j];
        cumulative_[std::size_t(i) * k + j] = acc;
        if (matrix_[std::size_t(i) * k + j] > 0.0) last_nonzero_[i] = j;
      }
    }
    posterior_.assign(matrix_.size(), 0.0f);
    for (int j = 0; j < k; ++j) {
      double column = 0.0;
      for (int i = 0; i < k; ++i) column += matrix_[std::size_t(i) * k + j];
      bool dominant = true;
      for (int i = 0; i < k; ++i) {
        const double c = matrix_[std::size_t(i) * k + j];
        posterior_[std::size_t(j) * k + i] = column > 0.0 ? float(c / column) : 1.0f / float(k);
        if (i != j && c >= matrix_[std::size_t(j) * k + j] && column > 0.0) dominant = false;
      }
      if (!dominant && logger)
        logger->log(LogLevel::kWarning,
                    "segmenter 'confusion': C[" + classes.names[j] + "][" + classes.names[j] +
                        "] is not the largest entry of its column, so a drawn '" +
                        classes.names[j] +
                        "' does not always make it the argmax: the measured confusion matrix "
                        "(argmax) will differ from the configured one");
    }
  }

  // Inverse-CDF draw from the row of the true class; rounding never picks a zero entry.
  int sample(int label, double u) const {
    const double* cum = &cumulative_[std::size_t(label) * k_];
    const int last = last_nonzero_[label];
    for (int j = 0; j < last; ++j)
      if (u < cum[j]) return j;
    return last;
  }

  std::uint64_t callSeed(const SegmenterInput& input) const {
    std::uint64_t h = 1469598103934665603ull;
    auto mix = [&h](const void* data, std::size_t bytes) {
      const auto* p = static_cast<const unsigned char*>(data);
      std::size_t i = 0;
      for (; i + 8 <= bytes; i += 8) {
        std::uint64_t w;
        std::memcpy(&w, p + i, 8);
        h = (h ^ w) * 0x100000001B3ull;
        h ^= h >> 29;
      }
      for (; i < bytes; ++i) h = (h ^ p[i]) * 0x100000001B3ull;
    };
    const int dims[2] = {input.labels.width, input.labels.height};
    mix(dims, sizeof(dims));
    mix(input.labels.data, input.labels.size());
    if (input.depth.data) mix(input.depth.data, input.depth.size() * sizeof(float));
    if (input.rgb.data) mix(input.rgb.data, input.rgb.size());
    if (input.camera) mix(input.camera->name.data(), input.camera->name.size());
    std::uint64_t x = seed_ ^ h;
    return Rng::splitmix(x);
  }

  int k_ = 0;
  std::uint64_t seed_ = 0;
  std::vector<double> matrix_;      // K x K, rows = true class
  std::vector<double> cumulative_;  // row-wise running sums of matrix_
  std::vector<int> last_nonzero_;   // per row, the last column with C > 0
  std::vector<float> posterior_;    // K x K, row j = the output for a drawn label j
};

}  // namespace nbv
