// Segmentation scores against confusion matrices computed by hand.
#include <gtest/gtest.h>

#include <cmath>

#include "metrics/segmentation_metrics.h"

namespace nbv {
namespace {

// rows = true class:  [5 1 0]
//                     [2 3 1]
//                     [0 0 0]   class 2 never true but predicted once
ConfusionMatrix handMatrix() {
  ConfusionMatrix m(3);
  m.add(0, 0, 5);
  m.add(0, 1, 1);
  m.add(1, 0, 2);
  m.add(1, 1, 3);
  m.add(1, 2, 1);
  return m;
}

TEST(SegmentationMetrics, CountsAndSums) {
  const ConfusionMatrix m = handMatrix();
  EXPECT_EQ(m.total(), 12u);
  EXPECT_EQ(m.truthCount(0), 6u);
  EXPECT_EQ(m.truthCount(2), 0u);
  EXPECT_EQ(m.predictedCount(0), 7u);
  EXPECT_EQ(m.predictedCount(2), 1u);
  EXPECT_THROW(ConfusionMatrix(3).add(3, 0), std::out_of_range);
  EXPECT_THROW(ConfusionMatrix(3).add(0, -1), std::out_of_range);
}

TEST(SegmentationMetrics, PerClassEq19RecallIou) {
  const SegmentationScores s = scoreConfusion(handMatrix());
  ASSERT_EQ(s.classes.size(), 3u);
  const ClassScores& c0 = s.classes[0];
  EXPECT_EQ(c0.tp, 5u);
  EXPECT_EQ(c0.fn, 1u);
  EXPECT_EQ(c0.fp, 2u);
  EXPECT_EQ(c0.tn, 4u);
  EXPECT_DOUBLE_EQ(c0.pixel_accuracy, 9.0 / 12.0);
  EXPECT_DOUBLE_EQ(c0.recall, 5.0 / 6.0);
  EXPECT_DOUBLE_EQ(c0.precision, 5.0 / 7.0);
  EXPECT_DOUBLE_EQ(c0.iou, 5.0 / 8.0);
  const ClassScores& c1 = s.classes[1];
  EXPECT_EQ(c1.tn, 5u);
  EXPECT_DOUBLE_EQ(c1.pixel_accuracy, 8.0 / 12.0);
  EXPECT_DOUBLE_EQ(c1.recall, 0.5);
  EXPECT_DOUBLE_EQ(c1.iou, 3.0 / 7.0);
  const ClassScores& c2 = s.classes[2];
  EXPECT_DOUBLE_EQ(c2.pixel_accuracy, 11.0 / 12.0);
  EXPECT_TRUE(std::isnan(c2.recall));  // no true pixels
  EXPECT_DOUBLE_EQ(c2.precision, 0.0);
  EXPECT_DOUBLE_EQ(c2.iou, 0.0);  // predicted but never true: counts as a miss
}

TEST(SegmentationMetrics, SummaryFigures) {
  const SegmentationScores s = scoreConfusion(handMatrix());
  EXPECT_EQ(s.pixels, 12u);
  EXPECT_DOUBLE_EQ(s.overall_accuracy, 8.0 / 12.0);
  EXPECT_DOUBLE_EQ(s.mean_accuracy, (5.0 / 6.0 + 0.5) / 2.0);  // class 2 has no truth: left out
  EXPECT_DOUBLE_EQ(s.mean_iou, (5.0 / 8.0 + 3.0 / 7.0 + 0.0) / 3.0);
  EXPECT_DOUBLE_EQ(s.frequency_weighted_accuracy, 0.5 * 5.0 / 8.0 + 0.5 * 3.0 / 7.0);
}

TEST(SegmentationMetrics, PerfectAndEmpty) {
  ConfusionMatrix perfect(4);
  perfect.add(0, 0, 10);
  perfect.add(2, 2, 30);  // classes 1 and 3 absent and never predicted
  const SegmentationScores s = scoreConfusion(perfect);
  EXPECT_DOUBLE_EQ(s.overall_accuracy, 1.0);
  EXPECT_DOUBLE_EQ(s.mean_accuracy, 1.0);
  EXPECT_DOUBLE_EQ(s.mean_iou, 1.0);
  EXPECT_DOUBLE_EQ(s.frequency_weighted_accuracy, 1.0);
  EXPECT_TRUE(std::isnan(s.classes[1].iou));
  EXPECT_DOUBLE_EQ(s.classes[1].pixel_accuracy, 1.0);  // all pixels are true negatives

  const SegmentationScores e = scoreConfusion(ConfusionMatrix(3));
  EXPECT_TRUE(std::isnan(e.overall_accuracy));
  EXPECT_TRUE(std::isnan(e.mean_iou));
}

TEST(SegmentationMetrics, MergeAddsCountsAndChecksSize) {
  ConfusionMatrix a = handMatrix(), b = handMatrix();
  a.merge(b);
  EXPECT_EQ(a.at(1, 0), 4u);
  EXPECT_EQ(a.total(), 24u);
  // Doubling every count leaves every ratio unchanged.
  EXPECT_DOUBLE_EQ(scoreConfusion(a).mean_iou, scoreConfusion(handMatrix()).mean_iou);
  EXPECT_THROW(a.merge(ConfusionMatrix(2)), std::invalid_argument);
}

}  // namespace
}  // namespace nbv
