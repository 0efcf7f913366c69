// Log-odds, probability, clamping and entropy helpers against closed-form values.
#include <gtest/gtest.h>

#include <cmath>

#include "map/log_odds.h"

namespace nbv {
namespace {

TEST(MapLogOdds, LogOddsOfOctomapDefaults) {
  // ln(7/3), ln(2/3): OctoMap's hit and miss probabilities.
  EXPECT_NEAR(logOdds(0.7), 0.8472978603872037, 1e-15);
  EXPECT_NEAR(logOdds(0.4), -0.4054651081081644, 1e-15);
  EXPECT_NEAR(logOdds(0.1192), -2.000027830777221, 1e-14);
  EXPECT_NEAR(logOdds(0.971), 3.5110306383048497, 1e-14);
  EXPECT_EQ(logOdds(0.5), 0.0);
}

TEST(MapLogOdds, ProbabilityInvertsLogOdds) {
  EXPECT_EQ(probability(0.0), 0.5);
  for (double p : {0.01, 0.1192, 0.4, 0.5, 0.7, 0.971, 0.99})
    EXPECT_NEAR(probability(logOdds(p)), p, 1e-15);
  EXPECT_NEAR(probability(std::log(3.0)), 0.75, 1e-15);
}

TEST(MapLogOdds, ClampKeepsValuesInside) {
  EXPECT_EQ(clampValue(5.0f, -2.0f, 3.5f), 3.5f);
  EXPECT_EQ(clampValue(-5.0f, -2.0f, 3.5f), -2.0f);
  EXPECT_EQ(clampValue(1.25f, -2.0f, 3.5f), 1.25f);
}

TEST(MapLogOdds, BinaryEntropy) {
  EXPECT_DOUBLE_EQ(entropyBinary(0.5), std::log(2.0));
  EXPECT_EQ(entropyBinary(0.0), 0.0);
  EXPECT_EQ(entropyBinary(1.0), 0.0);
  EXPECT_NEAR(entropyBinary(0.7), -0.7 * std::log(0.7) - 0.3 * std::log(0.3), 1e-15);
  EXPECT_NEAR(entropyBinary(0.7), 0.6108643020548935, 1e-15);
  EXPECT_NEAR(entropyBinary(0.3), entropyBinary(0.7), 1e-15);  // symmetric
}

TEST(MapLogOdds, PaperEntropyIsMinusPLogP) {
  EXPECT_DOUBLE_EQ(entropyPaper(0.5), 0.5 * std::log(2.0));
  EXPECT_EQ(entropyPaper(0.0), 0.0);
  EXPECT_EQ(entropyPaper(1.0), 0.0);
  EXPECT_NEAR(entropyPaper(0.7), 0.2496724607571127, 1e-15);
  // Not symmetric: eq. 14 as printed weighs occupied-leaning voxels differently.
  EXPECT_GT(std::abs(entropyPaper(0.3) - entropyPaper(0.7)), 0.1);
  // Its maximum is at p = 1/e, value 1/e.
  EXPECT_NEAR(entropyPaper(std::exp(-1.0)), std::exp(-1.0), 1e-15);
}

}  // namespace
}  // namespace nbv
