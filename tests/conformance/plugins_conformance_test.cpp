// Every plugin found in the build's plugin folder: loads, passes the ABI check, configures with
// defaults, rejects an unknown key, and gives sane output on edge input.
#include <gtest/gtest.h>

#include <cmath>

#include "loop/service_kit.h"
#include "built_plugins.h"
#include "plugin/guarded_plugins.h"
#include "render/rig.h"

namespace nbv {
namespace {

const PluginRegistry& registry() { return test::builtPlugins(); }

Bounds testWorkspace() { return Bounds{Vec3(-4, -4, 0.5), Vec3(4, 4, 4)}; }

TEST(Conformance, InTreePluginsAllLoadAndNoneIsRejected) {
  for (const auto& r : registry().rejected()) ADD_FAILURE() << r.path << ": " << r.reason;
  for (auto [kind, name] : std::vector<std::pair<PluginKind, std::string>>{
           {PluginKind::kSensorModel, "pinhole_rgbd"},
           {PluginKind::kSegmenter, "oracle"},
           {PluginKind::kGainFunction, "bircher"},
           {PluginKind::kPlanner, "rrt_nbv"}})
    EXPECT_NO_THROW(registry().find(kind, name)) << name;
}

class EveryPlugin : public ::testing::TestWithParam<std::string> {
 protected:
  const PluginEntry& entry() const {
    for (const auto& e : registry().all())
      if (std::string(kindName(e.kind())) + "/" + e.name() == GetParam()) return e;
    throw std::runtime_error("plugin vanished: " + GetParam());
  }
};

std::vector<std::string> pluginIds() {
  std::vector<std::string> ids;
  for (const auto& e : registry().all()) ids.push_back(std::string(kindName(e.kind())) + "/" + e.name());
  return ids;
}

// A gain for the planner's view-gain service.
std::unique_ptr<GuardedGainFunction> bircher(const Services& s) {
  auto g = createGainFunction(registry(), "bircher");
  g->configure(Params(), s);
  return g;
}

TEST_P(EveryPlugin, AbiMatchesAndInfoIsComplete) {
  const PluginEntry& e = entry();
  EXPECT_EQ(abiMismatch(*e.info), "");
  EXPECT_NE(std::string(e.info->version), "");
  EXPECT_NE(std::string(e.info->summary), "");
  EXPECT_NE(e.info->create, nullptr);
  EXPECT_NE(e.info->destroy, nullptr);
}

TEST_P(EveryPlugin, ConfiguresWithDefaultsAndRejectsAnUnknownKey) {
  const PluginEntry& e = entry();
  ServiceKit probe(paperClasses(), testWorkspace(), rigPreset("M3"), nullptr);
  auto gain = bircher(probe.services());
  ServiceKit kit(paperClasses(), testWorkspace(), rigPreset("M3"), gain.get());
  auto configureWith = [&](const Params& p) {
    switch (e.kind()) {
      case PluginKind::kSensorModel: createSensorModel(registry(), e.name())->configure(p, kit.services()); break;
      case PluginKind::kSegmenter: createSegmenter(registry(), e.name())->configure(p, kit.services()); break;
      case PluginKind::kGainFunction: createGainFunction(registry(), e.name())->configure(p, kit.services()); break;
      case PluginKind::kPlanner: createPlanner(registry(), e.name())->configure(p, kit.services()); break;
    }
  };
  Params defaults;
  EXPECT_NO_THROW(configureWith(defaults));
  for (const auto& d : defaults.docs()) EXPECT_FALSE(d.doc.empty()) << e.name() << "." << d.key << " has no doc";
  Params typo;
  typo.set("definitely_not_a_parameter", "1", "conformance.yaml:3");
  try {
    configureWith(typo);
    ADD_FAILURE() << e.name() << " accepted an unknown parameter";
  } catch (const PluginError& err) {
    const std::string msg = err.what();
    EXPECT_NE(msg.find("definitely_not_a_parameter"), std::string::npos) << msg;
    EXPECT_NE(msg.find("conformance.yaml:3"), std::string::npos) << msg;
  }
}

TEST_P(EveryPlugin, SaneOutputOnEdgeInput) {
  const PluginEntry& e = entry();
  ServiceKit probe(paperClasses(), testWorkspace(), rigPreset("M1"), nullptr);
  auto gain = bircher(probe.services());
  ServiceKit kit(paperClasses(), testWorkspace(), rigPreset("M1"), gain.get());
  const Services s = kit.services(7);
  const Camera cam = rigPreset("M1").cameras.front();
  switch (e.kind()) {
    case PluginKind::kSensorModel: {
      auto m = createSensorModel(registry(), e.name());
      m->configure(Params(), s);
      // No return stays no return; returns beyond range are dropped; all outputs finite.
      std::vector<float> depth = {0.0f, 0.0f, float(cam.intrinsics.max_range) + 5.0f, 3.0f};
      Rng rng(3);
      m->applyNoise(cam, ImageView<float>{depth.data(), 2, 2, 1}, rng);
      EXPECT_EQ(depth[0], 0.0f);
      EXPECT_EQ(depth[1], 0.0f);
      EXPECT_EQ(depth[2], 0.0f);
      EXPECT_TRUE(std::isfinite(depth[3]) && depth[3] >= 0.0f);
      std::vector<float> ranges = {0.3f, 1.0f, 10.0f, 19.9f}, lo(4);
      m->hitLogOdds(ranges, lo);
      m->hitLogOdds({}, {});
      const InverseModel inv = m->inverseModel();
      EXPECT_FALSE(inv.name.empty());
      EXPECT_LT(inv.clamp_min_log_odds, 0.0f);
      EXPECT_GT(inv.clamp_max_log_odds, 0.0f);
      break;
    }
    case PluginKind::kSegmenter: {
      auto seg = createSegmenter(registry(), e.name());
      seg->configure(Params(), s);
      const int K = paperClasses().size();
      for (auto [w, h] : std::vector<std::pair<int, int>>{{1, 1}, {8, 4}}) {
        const int n = w * h;
        std::vector<std::uint8_t> rgb(3 * n, 128), labels(n);
        for (int i = 0; i < n; ++i) labels[i] = i % 3 == 2 ? kNoLabel : std::uint8_t(i % K);
        std::vector<float> depth(n, 2.0f), probs(std::size_t(K) * n, -1.0f);
        SegmenterInput in{&cam, {rgb.data(), w, h, 3}, {depth.data(), w, h, 1}, {labels.data(), w, h, 1}};
        // The guarded wrapper throws unless every pixel is a distribution.
        EXPECT_NO_THROW(seg->segment(in, ProbabilityImage{probs.data(), w, h, K}));
      }
      break;
    }
    case PluginKind::kGainFunction: {
      auto g = createGainFunction(registry(), e.name());
      g->configure(Params(), s);
      g->evaluate(VoxelBatch{}, {});
      const int K = paperClasses().size();
      std::vector<float> p = {0.5f, 0.1f, 0.97f}, cls(3 * K, 1.0f / K), out(3, -1.0f);
      std::vector<std::uint8_t> obs = {0, 1, 1};
      VoxelBatch b{3, p.data(), obs.data(), g->needsClassProbabilities() ? cls.data() : nullptr, K, 0.064};
      g->evaluate(b, out);
      for (float v : out) EXPECT_TRUE(std::isfinite(v) && v >= 0.0f) << v;
      break;
    }
    case PluginKind::kPlanner: {
      auto planner = createPlanner(registry(), e.name());
      planner->configure(Params(), s);
      PlanRequest req{Pose{Vec3(0, 0, 2), 0.0}, 0, 0.0};
      const PlanResult r = planner->plan(req);  // empty map: only the bubble is flyable
      for (const Pose& p : r.path) EXPECT_TRUE(testWorkspace().contains(p.position));
      if (r.status != PlanStatus::kOk) {
        EXPECT_FALSE(r.reason.empty());
      }
      break;
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Plugins, EveryPlugin, ::testing::ValuesIn(pluginIds()),
                         [](const ::testing::TestParamInfo<std::string>& info) {
                           std::string n = info.param;
                           for (char& c : n)
                             if (!std::isalnum(static_cast<unsigned char>(c))) c = '_';
                           return n;
                         });

}  // namespace
}  // namespace nbv
