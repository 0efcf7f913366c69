// Segmentation scores from a confusion matrix (rows = true class, columns = predicted class):
// the paper's per-class pixel accuracy (eq. 19) and the four figures of its Table 1.
//
// Definitions (t_i = pixels of true class i, p_i = pixels predicted i, n_ii = correct, N = all):
//   pixel_accuracy(i) = (TP + TN) / N                          eq. 19
//   recall(i)         = n_ii / t_i          ("class accuracy"; undefined when t_i = 0)
//   iou(i)            = n_ii / (t_i + p_i - n_ii)              (undefined when t_i + p_i = 0)
//   overall accuracy  = sum n_ii / N
//   mean accuracy     = mean of recall(i) over classes with t_i > 0
//   mean IoU          = mean of iou(i) over classes with t_i + p_i > 0
//   freq.-weighted    = sum (t_i / N) iou(i): the "FreqW Acc" of Table 1, which is the
//                       frequency-weighted IoU of the common scoring code (a frequency-weighted
//                       recall would equal the overall accuracy, and Table 1's figures are below
//                       it)
// Undefined entries are NaN and left out of the means, so a class absent from a dataset neither
// helps nor hurts, unless it was predicted (then its IoU is 0 and counts).
#pragma once

#include <cstdint>
#include <vector>

namespace nbv {

class ConfusionMatrix {
 public:
  explicit ConfusionMatrix(int num_classes = 0);
  int size() const { return k_; }
  // Throws std::out_of_range for a class outside [0, size()).
  void add(int truth, int predicted, std::uint64_t count = 1);
  void merge(const ConfusionMatrix& other);  // sizes must match
  std::uint64_t at(int truth, int predicted) const {
    return counts_[std::size_t(truth) * k_ + predicted];
  }
  std::uint64_t total() const;
  std::uint64_t truthCount(int truth) const;          // row sum t_i
  std::uint64_t predictedCount(int predicted) const;  // column sum p_i

 private:
  int k_ = 0;
  std::vector<std::uint64_t> counts_;
};

struct ClassScores {
  std::uint64_t tp = 0, fp = 0, fn = 0, tn = 0;
  double pixel_accuracy = 0.0;  // eq. 19
  double recall = 0.0;          // NaN when the class has no true pixels
  double precision = 0.0;       // NaN when the class was never predicted
  double iou = 0.0;             // NaN when neither
};

struct SegmentationScores {
  std::vector<ClassScores> classes;
  std::uint64_t pixels = 0;
  double overall_accuracy = 0.0;
  double mean_accuracy = 0.0;
  double frequency_weighted_accuracy = 0.0;  // frequency-weighted IoU ("FreqW Acc")
  double mean_iou = 0.0;
};

// All figures; with no pixels at all every figure is NaN.
SegmentationScores scoreConfusion(const ConfusionMatrix& m);

}  // namespace nbv
