#include "metrics/segmentation_metrics.h"

#include <limits>
#include <stdexcept>
#include <string>

namespace nbv {

ConfusionMatrix::ConfusionMatrix(int num_classes)
    : k_(num_classes), counts_(std::size_t(num_classes) * num_classes, 0) {
  if (num_classes < 0) throw std::invalid_argument("ConfusionMatrix: negative class count");
}

void ConfusionMatrix::add(int truth, int predicted, std::uint64_t count) {
  if (truth < 0 || truth >= k_ || predicted < 0 || predicted >= k_)
    throw std::out_of_range("ConfusionMatrix::add: class (" + std::to_string(truth) + ", " +
                            std::to_string(predicted) + ") outside [0, " + std::to_string(k_) +
                            ")");
  counts_[std::size_t(truth) * k_ + predicted] += count;
}

void ConfusionMatrix::merge(const ConfusionMatrix& other) {
  if (other.k_ != k_)
    throw std::invalid_argument("ConfusionMatrix::merge: " + std::to_string(other.k_) +
                                " classes into " + std::to_string(k_));
  for (std::size_t i = 0; i < counts_.size(); ++i) counts_[i] += other.counts_[i];
}

std::uint64_t ConfusionMatrix::total() const {
  std::uint64_t n = 0;
  for (auto c : counts_) n += c;
  return n;
}

std::uint64_t ConfusionMatrix::truthCount(int truth) const {
  std::uint64_t n = 0;
  for (int j = 0; j < k_; ++j) n += at(truth, j);
  return n;
}

std::uint64_t ConfusionMatrix::predictedCount(int predicted) const {
  std::uint64_t n = 0;
  for (int i = 0; i < k_; ++i) n += at(i, predicted);
  return n;
}

SegmentationScores scoreConfusion(const ConfusionMatrix& m) {
  constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
  const int k = m.size();
  SegmentationScores s;
  s.pixels = m.total();
  s.classes.resize(k);
  const double n = double(s.pixels);
  std::uint64_t correct = 0;
  double acc_sum = 0.0, iou_sum = 0.0, fw = 0.0;
  int acc_count = 0, iou_count = 0;
  for (int i = 0; i < k; ++i) {
    ClassScores& c = s.classes[i];
    const std::uint64_t t = m.truthCount(i), p = m.predictedCount(i);
    c.tp = m.at(i, i);
    c.fn = t - c.tp;
    c.fp = p - c.tp;
    c.tn = s.pixels - c.tp - c.fn - c.fp;
    correct += c.tp;
    c.pixel_accuracy = s.pixels ? double(c.tp + c.tn) / n : kNaN;
    c.recall = t ? double(c.tp) / double(t) : kNaN;
    c.precision = p ? double(c.tp) / double(p) : kNaN;
    const std::uint64_t uni = t + p - c.tp;
    c.iou = uni ? double(c.tp) / double(uni) : kNaN;
    if (t) {
      acc_sum += c.recall;
      ++acc_count;
    }
    if (uni) {
      iou_sum += c.iou;
      ++iou_count;
      fw += double(t) / n * c.iou;
    }
  }
  s.overall_accuracy = s.pixels ? double(correct) / n : kNaN;
  s.mean_accuracy = acc_count ? acc_sum / acc_count : kNaN;
  s.mean_iou = iou_count ? iou_sum / iou_count : kNaN;
  s.frequency_weighted_accuracy = s.pixels ? fw : kNaN;
  return s;
}

}  // namespace nbv
