// The `confusion` segmenter: the confusion matrix measured over many pixels matches the
// configured one within sampling error; outputs are the normalised columns; draws depend on the
// input and seed only; bad matrices are rejected naming the key.
#include <gtest/gtest.h>

#include <cmath>

#include "plugins/segmenters/confusion/confusion.h"

namespace nbv {
namespace {

// Rows = true class; every row sums to 1; C[j][j] is the largest entry of each column, so the
// argmax of the output is the drawn label. Includes exact zeros.
const std::vector<double> kMatrix = {0.70, 0.05, 0.10, 0.15, 0.00,  //
                                     0.00, 0.98, 0.00, 0.00, 0.02,  //
                                     0.05, 0.00, 0.85, 0.05, 0.05,  //
                                     0.10, 0.00, 0.05, 0.80, 0.05,  //
                                     0.02, 0.03, 0.05, 0.10, 0.80};

Params matrixParams(const std::vector<double>& m) {
  Params p("segmenter 'confusion'");
  ParamValue v;
  v.is_list = true;
  v.where = "test.yaml:4";
  for (double x : m) v.items.push_back(std::to_string(x));
  p.set("matrix", v);
  return p;
}

struct Image {
  int w, h;
  std::vector<std::uint8_t> rgb, labels;
  std::vector<float> depth, probs;
  Camera cam;
  Image(int w_, int h_, int k)
      : w(w_),
        h(h_),
        rgb(3 * w_ * h_, 0),
        labels(w_ * h_),
        depth(w_ * h_, 1.0f),
        probs(std::size_t(k) * w_ * h_) {
    cam.name = "front";
  }
  SegmenterInput input() const {
    return {&cam, {rgb.data(), w, h, 3}, {depth.data(), w, h, 1}, {labels.data(), w, h, 1}};
  }
  ProbabilityImage out(int k) { return {probs.data(), w, h, k}; }
  int argmax(int k, std::size_t p) const {
    int best = 0;
    for (int c = 1; c < k; ++c)
      if (probs[c * std::size_t(w) * h + p] > probs[best * std::size_t(w) * h + p]) best = c;
    return best;
  }
};

TEST(ConfusionSegmenter, MeasuredMatrixMatchesConfiguredWithinSamplingError) {
  const ClassSet classes = paperClasses();
  const int k = classes.size();
  Services s;
  s.classes = &classes;
  s.seed = 42;
  ConfusionSegmenter seg;
  seg.configure(matrixParams(kMatrix), s);
  // 20 images of 256 x 100 pixels; each image row holds one true class, cycling.
  std::vector<std::vector<double>> counts(k, std::vector<double>(k, 0.0));
  std::vector<double> rows(k, 0.0);
  Image img(256, 100, k);
  for (int n = 0; n < 20; ++n) {
    for (int y = 0; y < img.h; ++y)
      for (int x = 0; x < img.w; ++x) img.labels[y * img.w + x] = std::uint8_t((y + n) % k);
    img.depth[0] = float(n);  // a new image content -> a new draw
    seg.segment(img.input(), img.out(k));
    for (std::size_t p = 0; p < img.labels.size(); ++p) {
      counts[img.labels[p]][img.argmax(k, p)] += 1.0;
      rows[img.labels[p]] += 1.0;
    }
  }
  double worst_sigma = 0.0;
  for (int i = 0; i < k; ++i)
    for (int j = 0; j < k; ++j) {
      const double c = kMatrix[i * k + j], measured = counts[i][j] / rows[i];
      if (c == 0.0) {
        EXPECT_EQ(counts[i][j], 0.0) << i << "," << j;  // a zero entry is never drawn
        continue;
      }
      const double sigma = std::sqrt(c * (1.0 - c) / rows[i]);
      worst_sigma = std::max(worst_sigma, std::abs(measured - c) / sigma);
      EXPECT_LE(std::abs(measured - c), 4.5 * sigma)
          << "C[" << i << "][" << j << "] = " << c << " measured " << measured;
    }
  std::printf("confusion: worst deviation %.2f sigma over %.0f pixels per class\n", worst_sigma,
              rows[0]);
}

TEST(ConfusionSegmenter, EmitsTheNormalisedColumnOfTheDrawnLabel) {
  const ClassSet classes = paperClasses();
  const int k = classes.size();
  Services s;
  s.classes = &classes;
  ConfusionSegmenter seg;
  seg.configure(matrixParams(kMatrix), s);
  Image img(64, 8, k);
  for (std::size_t p = 0; p < img.labels.size(); ++p) img.labels[p] = std::uint8_t(p % k);
  img.labels[5] = kNoLabel;
  seg.segment(img.input(), img.out(k));
  const std::size_t plane = img.labels.size();
  for (std::size_t p = 0; p < plane; ++p) {
    if (p == 5) {
      for (int c = 0; c < k; ++c) EXPECT_FLOAT_EQ(img.probs[c * plane + p], 0.2f);
      continue;
    }
    const int j = img.argmax(k, p);
    double column = 0.0;
    for (int i = 0; i < k; ++i) column += kMatrix[i * k + j];
    for (int i = 0; i < k; ++i)
      EXPECT_NEAR(img.probs[i * plane + p], kMatrix[i * k + j] / column, 1e-6);
  }
}

TEST(ConfusionSegmenter, DrawsDependOnSeedAndImageNotOnTheInstance) {
  const ClassSet classes = paperClasses();
  const int k = classes.size();
  Services s;
  s.classes = &classes;
  s.seed = 7;
  ConfusionSegmenter a, b, c;
  a.configure(Params(), s);
  b.configure(Params(), s);
  s.seed = 8;
  c.configure(Params(), s);
  Image ia(32, 32, k), ib(32, 32, k), ic(32, 32, k);
  for (Image* im : {&ia, &ib, &ic})
    for (std::size_t p = 0; p < im->labels.size(); ++p) im->labels[p] = std::uint8_t(p % k);
  a.segment(ib.input(), ib.out(k));  // a earlier call on instance a must not matter
  a.segment(ia.input(), ia.out(k));
  b.segment(ib.input(), ib.out(k));
  c.segment(ic.input(), ic.out(k));
  EXPECT_EQ(ia.probs, ib.probs);
  EXPECT_NE(ia.probs, ic.probs);
}

TEST(ConfusionSegmenter, DefaultIsAccuracyOnTheDiagonalAndRowsByName) {
  const ClassSet classes = paperClasses();
  Services s;
  s.classes = &classes;
  ConfusionSegmenter seg;
  Params p("segmenter 'confusion'");
  p.set("accuracy", "0.6");
  ParamValue row;
  row.is_list = true;
  row.items = {"0", "0", "0", "1", "0"};
  p.set("matrix.Vessel", row);
  seg.configure(p, s);
  const auto& m = seg.matrix();
  EXPECT_DOUBLE_EQ(m[0], 0.6);
  EXPECT_DOUBLE_EQ(m[1], 0.1);
  EXPECT_DOUBLE_EQ(m[3 * 5 + 3], 1.0);
  EXPECT_DOUBLE_EQ(m[3 * 5 + 0], 0.0);
  EXPECT_TRUE(p.unread().empty());
}

std::string configureError(const Params& p) {
  const ClassSet classes = paperClasses();
  Services s;
  s.classes = &classes;
  ConfusionSegmenter seg;
  try {
    seg.configure(p, s);
  } catch (const ParamError& e) {
    return e.what();
  }
  return "";
}

TEST(ConfusionSegmenter, RejectsBadMatricesNamingTheKey) {
  std::vector<double> not_stochastic = kMatrix;
  not_stochastic[0] = 0.69;
  std::string e = configureError(matrixParams(not_stochastic));
  EXPECT_NE(e.find("test.yaml:4"), std::string::npos) << e;
  EXPECT_NE(e.find("key 'matrix'"), std::string::npos) << e;
  EXPECT_NE(e.find("sums to 0.99"), std::string::npos) << e;
  EXPECT_EQ(e.find('\n'), std::string::npos) << e;

  std::vector<double> negative = kMatrix;
  negative[0] = 0.75;
  negative[1] = -0.05;
  e = configureError(matrixParams(negative));
  EXPECT_NE(e.find(">= 0"), std::string::npos) << e;

  e = configureError(matrixParams({1, 0, 0, 1}));
  EXPECT_NE(e.find("expected K*K = 25"), std::string::npos) << e;

  Params by_name("segmenter 'confusion'");
  ParamValue row;
  row.is_list = true;
  row.items = {"1", "0", "0", "0", "0"};
  by_name.set("matrix.Boat", row);
  e = configureError(by_name);
  EXPECT_NE(e.find("key 'matrix.Boat'"), std::string::npos) << e;
  EXPECT_NE(e.find("no class 'Boat'"), std::string::npos) << e;

  Params acc("segmenter 'confusion'");
  acc.set("accuracy", "1.5");
  EXPECT_NE(configureError(acc).find("key 'accuracy'"), std::string::npos);
}

}  // namespace
}  // namespace nbv
