// The gain plugins' per-voxel values against closed forms on synthetic voxel states.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "plugins/gains/bircher/bircher_gain.h"
#include "plugins/gains/entropy/entropy_gain.h"
#include "plugins/gains/semantic/semantic_gain.h"

namespace nbv {
namespace {

// Three voxels: unknown, observed free at 0.2, observed occupied at 0.9.
struct Batch {
  std::vector<float> p{0.5f, 0.2f, 0.9f};
  std::vector<std::uint8_t> observed{0, 1, 1};
  std::vector<float> probs;
  VoxelBatch view(int num_classes = 0) const {
    VoxelBatch b;
    b.size = p.size();
    b.p_occupied = p.data();
    b.observed = observed.data();
    b.class_probs = probs.empty() ? nullptr : probs.data();
    b.num_classes = num_classes;
    b.voxel_volume = 0.064;
    return b;
  }
};

std::vector<float> run(const GainFunction& g, const VoxelBatch& b) {
  std::vector<float> out(b.size, -1.0f);
  g.evaluate(b, out);
  return out;
}

double h(double p) { return p > 0 ? -p * std::log(p) : 0.0; }

TEST(EntropyGain, PaperDefaultIsMinusPLnP) {
  EntropyGain g;
  g.configure(Params("gain"), Services{});
  const auto v = run(g, Batch{}.view());
  EXPECT_NEAR(v[0], 0.5 * std::log(2.0), 1e-6);  // unknown: -0.5 ln 0.5
  EXPECT_NEAR(v[1], -0.2 * std::log(0.2), 1e-6);
  EXPECT_NEAR(v[2], -0.9 * std::log(0.9), 1e-6);
  EXPECT_GT(v[0], 0.0f);  // a gain, not eq. 17's negative
}

TEST(EntropyGain, BinaryOptionAndVolume) {
  Params p("gain");
  p.set("entropy", "binary");
  p.set("volume_factor", "true");
  EntropyGain g;
  g.configure(p, Services{});
  const auto v = run(g, Batch{}.view());
  EXPECT_NEAR(v[0], 0.064 * std::log(2.0), 1e-7);
  EXPECT_NEAR(v[1], 0.064 * (h(0.2) + h(0.8)), 1e-7);
  EXPECT_NEAR(v[2], 0.064 * (h(0.9) + h(0.1)), 1e-7);
}

TEST(EntropyGain, RejectsUnknownEntropyKind) {
  Params p("gain");
  p.set("entropy", "shannon", "run.yaml:7");
  EntropyGain g;
  try {
    g.configure(p, Services{});
    FAIL() << "expected ParamError";
  } catch (const ParamError& e) {
    EXPECT_NE(std::string(e.what()).find("run.yaml:7"), std::string::npos);
  }
}

TEST(BircherGain, WeightsAndThreshold) {
  Params p("gain");
  p.set("free", "0.25");
  p.set("occupied", "0.5");
  BircherGain g;
  g.configure(p, Services{});
  const auto v = run(g, Batch{}.view());
  EXPECT_FLOAT_EQ(v[0], 1.0f);
  EXPECT_FLOAT_EQ(v[1], 0.25f);
  EXPECT_FLOAT_EQ(v[2], 0.5f);
}

class SemanticGainTest : public ::testing::Test {
 protected:
  ClassSet classes = paperClasses();  // Unknown, Sky, Floor, Vessel, Harbor wall
  Services services() const {
    Services s;
    s.classes = &classes;
    return s;
  }
  // Voxel 0 unknown (uniform), voxel 1 free and sure of Floor, voxel 2 occupied, Vessel at 0.5.
  Batch batch() const {
    Batch b;
    b.probs = {0.2f,   0.2f,   0.2f,   0.2f, 0.2f,  //
               0.0f,   0.0f,   1.0f,   0.0f, 0.0f,  //
               0.125f, 0.125f, 0.125f, 0.5f, 0.125f};
    return b;
  }
};

TEST_F(SemanticGainTest, UniformPresetIsNormalised) {
  SemanticGain g;
  g.configure(Params("gain"), services());
  for (double w : g.weights()) EXPECT_DOUBLE_EQ(w, 0.2);  // eq. 25's 0.25 x 5, normalised
  const Batch b = batch();
  const auto v = run(g, b.view(5));
  EXPECT_NEAR(v[0], h(0.5) * h(0.2), 1e-6);  // 0.2 * 5 * h(0.2)
  EXPECT_NEAR(v[1], 0.0, 1e-7);              // class known exactly: no semantic entropy
  EXPECT_NEAR(v[2], h(0.9) * 0.2 * (h(0.5) + 4 * h(0.125)), 1e-6);
}

TEST_F(SemanticGainTest, VesselBiasWeightsByName) {
  Params p("gain");
  p.set("preset", "vessel_bias");
  SemanticGain g;
  g.configure(p, services());
  EXPECT_NEAR(g.weights()[3], 0.6, 1e-12);  // Vessel, wherever it is in the class list
  EXPECT_NEAR(g.weights()[0], 0.1, 1e-12);
  const Batch b = batch();
  const auto v = run(g, b.view(5));
  // An unknown voxel's classes are uniform, so any normalised weights give the same value.
  EXPECT_NEAR(v[0], h(0.5) * h(0.2), 1e-6);
  EXPECT_NEAR(v[2], h(0.9) * (0.6 * h(0.5) + 0.4 * h(0.125)), 1e-6);
}

TEST_F(SemanticGainTest, OverridesAndBinary) {
  classes.names = {"Vessel", "Unknown", "Harbor wall", "Sky", "Floor"};  // another order
  Params p("gain");
  p.set("weights.Vessel", "3");
  p.set("weights.Floor", "0");
  p.set("entropy", "binary");
  SemanticGain g;
  g.configure(p, services());
  // Raw 3, 1, 1, 1, 0 -> sum 6.
  EXPECT_NEAR(g.weights()[0], 0.5, 1e-12);
  EXPECT_NEAR(g.weights()[4], 0.0, 1e-12);
  Batch b;
  b.p = {0.5f};
  b.observed = {0};
  b.probs = {0.5f, 0.5f, 0.0f, 0.0f, 0.0f};
  const auto v = run(g, b.view(5));
  EXPECT_NEAR(v[0], std::log(2.0) * (0.5 * h(0.5) + h(0.5) / 6.0), 1e-6);
}

TEST_F(SemanticGainTest, RejectsUnknownClassAndPreset) {
  Params p("gain");
  p.set("weights.Boat", "1", "run.yaml:9");
  SemanticGain g;
  EXPECT_THROW(g.configure(p, services()), ParamError);
  Params q("gain");
  q.set("preset", "vessel");
  EXPECT_THROW(g.configure(q, services()), ParamError);
  Params r("gain");
  r.set("weights.Vessel", "-1");
  EXPECT_THROW(g.configure(r, services()), ParamError);
}

}  // namespace
}  // namespace nbv
