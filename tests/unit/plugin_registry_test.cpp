#include <gtest/gtest.h>

#include <nbv/planner.h>

#include "plugin/plugin_registry.h"

namespace nbv {
namespace {

PluginInfo goodInfo() {
  return PluginInfo{kPluginInfoVersion, std::uint32_t(PluginKind::kPlanner), kPlannerApi, "p", "1",
                    NBV_BUILD_FINGERPRINT, "s", nullptr, nullptr};
}

TEST(Abi, MatchingInfoIsAccepted) { EXPECT_EQ(abiMismatch(goodInfo()), ""); }

TEST(Abi, ApiNumberMismatchIsNamed) {
  PluginInfo info = goodInfo();
  info.api = kPlannerApi + 1;
  const std::string why = abiMismatch(info);
  EXPECT_NE(why.find("planner API " + std::to_string(kPlannerApi + 1)), std::string::npos) << why;
}

TEST(Abi, FingerprintMismatchSaysWhichFieldDiffers) {
  PluginInfo info = goodInfo();
  const std::string host = "sdk=0.1.0;compiler=12.2;cxx11abi=1";
  info.fingerprint = "sdk=0.1.0;compiler=12.2;cxx11abi=0";
  const std::string why = abiMismatch(info, host.c_str());
  EXPECT_NE(why.find("cxx11abi plugin 0 vs host 1"), std::string::npos) << why;
  EXPECT_EQ(why.find("compiler"), std::string::npos) << why;
}

TEST(Abi, UnknownKindAndLayoutAreRefused) {
  PluginInfo info = goodInfo();
  info.kind = 99;
  EXPECT_NE(abiMismatch(info).find("unknown plugin kind"), std::string::npos);
  info = goodInfo();
  info.info_version = 7;
  EXPECT_NE(abiMismatch(info).find("layout"), std::string::npos);
}

TEST(Registry, NonPluginLibraryIsRejectedWithReason) {
  PluginRegistry r;
  EXPECT_FALSE(r.load("/lib/x86_64-linux-gnu/libm.so.6"));
  ASSERT_EQ(r.rejected().size(), 1u);
  EXPECT_NE(r.rejected()[0].reason.find("nbv_plugin_info"), std::string::npos);
  EXPECT_FALSE(r.load("/nonexistent/nbv_x.so"));
  EXPECT_NE(r.rejected()[1].reason.find("cannot load"), std::string::npos);
}

TEST(Registry, UnknownTypeListsAvailableOnes) {
  PluginRegistry r;
  r.scan({NBV_PLUGIN_DIR});
  try {
    r.find(PluginKind::kPlanner, "no_such_planner");
    FAIL() << "expected PluginError";
  } catch (const PluginError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("unknown planner type 'no_such_planner'"), std::string::npos) << msg;
    EXPECT_NE(msg.find("rrt_nbv"), std::string::npos) << msg;
  }
}

}  // namespace
}  // namespace nbv
