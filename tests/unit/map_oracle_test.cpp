// The oracle segmenter's logic, compiled in (nothing is loaded): the distribution it gives a
// labelled and an unlabelled pixel, and its confidence bounds.
#include <gtest/gtest.h>

#include <vector>

#include "plugins/segmenters/oracle/oracle.h"

namespace nbv {
namespace {

ClassSet fiveClasses() {
  ClassSet c;
  c.names = {"Unknown", "Sky", "Floor", "Vessel", "Harbor wall"};
  return c;
}

TEST(Oracle, ConfidenceOnTheTruthAndTheRestSpread) {
  const ClassSet classes = fiveClasses();
  Services services;
  services.classes = &classes;
  Params params("segmenter");
  params.set("confidence", "0.9");
  Oracle oracle;
  oracle.configure(params, services);
  EXPECT_TRUE(oracle.usesGroundTruth());

  const std::vector<std::uint8_t> labels{3, 0, kNoLabel, 7};
  std::vector<float> probs(5 * 4, -1.0f);
  SegmenterInput in;
  in.labels = ImageView<const std::uint8_t>{labels.data(), 2, 2, 1};
  ProbabilityImage out{probs.data(), 2, 2, 5};
  oracle.segment(in, out);
  for (int k = 0; k < 5; ++k) {
    EXPECT_FLOAT_EQ(out.plane(k)[0], k == 3 ? 0.9f : 0.025f);
    EXPECT_FLOAT_EQ(out.plane(k)[1], k == 0 ? 0.9f : 0.025f);
    EXPECT_FLOAT_EQ(out.plane(k)[2], 0.2f);  // no label: uniform
    EXPECT_FLOAT_EQ(out.plane(k)[3], 0.2f);  // not a class of the run: uniform
  }
  for (int p = 0; p < 4; ++p) {
    double sum = 0.0;
    for (int k = 0; k < 5; ++k) sum += out.plane(k)[p];
    EXPECT_NEAR(sum, 1.0, 1e-6);
  }
}

TEST(Oracle, ConfidenceMustBeBetweenOneOverKAndOne) {
  const ClassSet classes = fiveClasses();
  Services services;
  services.classes = &classes;
  for (const char* bad : {"0.19", "1.01", "-0.5"}) {
    Params params("segmenter");
    params.set("confidence", bad, "run.yaml:9");
    Oracle oracle;
    EXPECT_THROW(oracle.configure(params, services), ParamError) << bad;
  }
  for (const char* good : {"0.2", "1.0"}) {
    Params params("segmenter");
    params.set("confidence", good);
    Oracle oracle;
    EXPECT_NO_THROW(oracle.configure(params, services)) << good;
  }
}

TEST(Oracle, RejectsMissingOrMismatchedLabels) {
  Oracle oracle;
  oracle.configure(Params("segmenter"), Services{});
  std::vector<float> probs(5 * 4);
  ProbabilityImage out{probs.data(), 2, 2, 5};
  SegmenterInput none;
  EXPECT_THROW(oracle.segment(none, out), std::invalid_argument);
  const std::vector<std::uint8_t> labels(9, 1);
  SegmenterInput wrong;
  wrong.labels = ImageView<const std::uint8_t>{labels.data(), 3, 3, 1};
  EXPECT_THROW(oracle.segment(wrong, out), std::invalid_argument);
}

}  // namespace
}  // namespace nbv
