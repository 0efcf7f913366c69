// Camera rigs: presets, extrinsics, intrinsics, YAML rigs.
#include <gtest/gtest.h>

#include <cmath>

#include "render/renderer.h"
#include "render/rig.h"

namespace nbv {
namespace {

constexpr double kDeg = M_PI / 180.0;

std::vector<std::string> names(const Rig& rig) {
  std::vector<std::string> n;
  for (const auto& c : rig.cameras) n.push_back(c.name);
  return n;
}

Vec3 axis(const Camera& c) { return c.body_T_camera.linear() * Vec3::UnitZ(); }

void expectVec(const Vec3& got, const Vec3& want) {
  EXPECT_LT((got - want).norm(), 1e-12) << got.transpose() << " vs " << want.transpose();
}

TEST(RenderRig, PresetCamerasAndNames) {
  EXPECT_EQ(names(rigPreset("M1")), (std::vector<std::string>{"front"}));
  EXPECT_EQ(names(rigPreset("M3")), (std::vector<std::string>{"front", "left", "right"}));
  EXPECT_EQ(names(rigPreset("M5")),
            (std::vector<std::string>{"front", "left", "right", "back", "bottom"}));
  EXPECT_EQ(rigPreset("M5").name, "M5");
  try {
    rigPreset("M4");
    FAIL() << "M4 accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("expected M1, M3 or M5"), std::string::npos);
  }
}

TEST(RenderRig, PresetExtrinsics) {
  const Rig rig = rigPreset("M5");
  expectVec(axis(rig.cameras[0]), Vec3::UnitX());
  expectVec(axis(rig.cameras[1]), Vec3::UnitY());
  expectVec(axis(rig.cameras[2]), -Vec3::UnitY());
  expectVec(axis(rig.cameras[3]), -Vec3::UnitX());
  expectVec(axis(rig.cameras[4]), -Vec3::UnitZ());
  expectVec(rig.cameras[0].body_T_camera.translation(), Vec3(0.15, 0, 0));
  expectVec(rig.cameras[1].body_T_camera.translation(), Vec3(0, 0.15, 0));
  expectVec(rig.cameras[2].body_T_camera.translation(), Vec3(0, -0.15, 0));
  expectVec(rig.cameras[3].body_T_camera.translation(), Vec3(-0.15, 0, 0));
  expectVec(rig.cameras[4].body_T_camera.translation(), Vec3(0, 0, -0.1));
  // OpenCV camera frame: image right and image down in the body frame.
  const auto& front = rig.cameras[0].body_T_camera.linear();
  expectVec(front * Vec3::UnitX(), -Vec3::UnitY());
  expectVec(front * Vec3::UnitY(), -Vec3::UnitZ());
  const auto& left = rig.cameras[1].body_T_camera.linear();
  expectVec(left * Vec3::UnitX(), Vec3::UnitX());  // looking left, the nose is to the right
  const auto& bottom = rig.cameras[4].body_T_camera.linear();
  expectVec(bottom * Vec3::UnitX(), -Vec3::UnitY());
  expectVec(bottom * Vec3::UnitY(), -Vec3::UnitX());  // image top points forward
  for (const auto& c : rig.cameras) {
    const Eigen::Matrix3d r = c.body_T_camera.linear();
    EXPECT_LT((r.transpose() * r - Eigen::Matrix3d::Identity()).norm(), 1e-12);
    EXPECT_NEAR(r.determinant(), 1.0, 1e-12);
  }
}

TEST(RenderRig, PresetIntrinsics) {
  const Rig rig = rigPreset("M5");
  const CameraIntrinsics& f = rig.cameras[0].intrinsics;
  EXPECT_EQ(f.width, 512);
  EXPECT_EQ(f.height, 288);
  EXPECT_DOUBLE_EQ(f.fx, 256.0 / std::tan(55 * kDeg));
  EXPECT_DOUBLE_EQ(f.fy, f.fx);
  EXPECT_DOUBLE_EQ(f.cx, 256.0);
  EXPECT_DOUBLE_EQ(f.cy, 144.0);
  EXPECT_DOUBLE_EQ(f.min_range, 0.3);
  EXPECT_DOUBLE_EQ(f.max_range, 20.0);
  for (int i = 1; i < 5; ++i) {
    const CameraIntrinsics& k = rig.cameras[i].intrinsics;
    EXPECT_NEAR(k.fx, 256.0, 1e-9);  // 90 degrees over 512 pixels
    EXPECT_EQ(k.width, 512);
    EXPECT_EQ(k.height, 288);
    EXPECT_DOUBLE_EQ(k.min_range, 0.1);
    EXPECT_DOUBLE_EQ(k.max_range, 15.0);
  }
}

TEST(RenderRig, PixelRays) {
  const Rig rig = rigPreset("M3");
  for (const auto& cam : rig.cameras) {
    const CameraIntrinsics& k = cam.intrinsics;
    // The principal point (cx, cy) is the centre of "pixel" (cx - 0.5, cy - 0.5).
    const Vec3 centre = pixelRay(k, k.cx - 0.5, k.cy - 0.5);
    expectVec(centre, Vec3::UnitZ());
    expectVec(cam.body_T_camera.linear() * centre, axis(cam));
  }
  // The image's left border (x = -0.5 as a pixel centre) is at half the horizontal FOV.
  const CameraIntrinsics& f = rig.cameras[0].intrinsics;
  const Vec3 left = pixelRay(f, -0.5, f.cy - 0.5);
  EXPECT_NEAR(std::atan2(-left.x(), left.z()), 55 * kDeg, 1e-12);
  // Pixel (0, 0) looks up and to the left: negative x and y in the camera frame.
  const Vec3 corner = pixelRay(f, 0, 0);
  EXPECT_DOUBLE_EQ(corner.x(), (0.5 - 256.0) / f.fx);
  EXPECT_DOUBLE_EQ(corner.y(), (0.5 - 144.0) / f.fy);
  EXPECT_EQ(corner.z(), 1.0);
}

TEST(RenderRig, CameraLookingForwardPitchAndYaw) {
  const Transform up = cameraLookingForward(Vec3(1, 2, 3), 0, 30 * kDeg);
  expectVec(up.linear() * Vec3::UnitZ(), Vec3(std::cos(30 * kDeg), 0, std::sin(30 * kDeg)));
  expectVec(up.translation(), Vec3(1, 2, 3));
  const Transform yawed = cameraLookingForward(Vec3::Zero(), 45 * kDeg, 0);
  expectVec(yawed.linear() * Vec3::UnitZ(), Vec3(std::sqrt(0.5), std::sqrt(0.5), 0));
  expectVec(yawed.linear() * Vec3::UnitY(), -Vec3::UnitZ());  // image down stays world down
}

TEST(RenderRig, IntrinsicsFromFov) {
  const CameraIntrinsics k = intrinsicsFromFov(640, 480, 90 * kDeg, 0.5, 10);
  EXPECT_NEAR(k.fx, 320.0, 1e-9);
  EXPECT_NEAR(k.fy, 320.0, 1e-9);
  EXPECT_EQ(k.cx, 320.0);
  EXPECT_EQ(k.cy, 240.0);
  EXPECT_EQ(k.min_range, 0.5);
  EXPECT_EQ(k.max_range, 10.0);
}

TEST(RenderRig, FromYaml) {
  EXPECT_EQ(names(rigFromYaml(YAML::Load("M3"), "cfg")), names(rigPreset("M3")));
  EXPECT_EQ(names(rigFromYaml(YAML::Load("{preset: M5}"), "cfg")), names(rigPreset("M5")));
  const Rig rig = rigFromYaml(YAML::Load(R"(
cameras:
  - {name: a, width: 64, height: 48, hfov_deg: 90, min_range: 0.5, max_range: 9,
     position: [0.1, 0.2, 0.3], yaw_deg: 90}
  - {name: b, fx: 100, fy: 110, cx: 30, min_range: 0.1, max_range: 5, pitch_deg: -90}
)"),
                              "cfg");
  EXPECT_EQ(rig.name, "custom");
  ASSERT_EQ(rig.cameras.size(), 2u);
  const Camera& a = rig.cameras[0];
  EXPECT_EQ(a.intrinsics.width, 64);
  EXPECT_NEAR(a.intrinsics.fx, 32.0, 1e-9);
  EXPECT_EQ(a.intrinsics.max_range, 9.0);
  expectVec(a.body_T_camera.translation(), Vec3(0.1, 0.2, 0.3));
  expectVec(axis(a), Vec3::UnitY());
  const Camera& b = rig.cameras[1];
  EXPECT_EQ(b.intrinsics.width, 512);
  EXPECT_EQ(b.intrinsics.fy, 110.0);
  EXPECT_EQ(b.intrinsics.cx, 30.0);
  EXPECT_EQ(b.intrinsics.cy, 144.0);
  expectVec(axis(b), -Vec3::UnitZ());
}

std::string yamlError(const std::string& text) {
  try {
    rigFromYaml(YAML::Load(text), "run.yaml");
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "";
}

TEST(RenderRig, FromYamlErrors) {
  EXPECT_EQ(yamlError("M7").rfind("run.yaml:1: unknown rig preset 'M7'", 0), 0u);
  EXPECT_EQ(yamlError("cameras:\n  - name: a\n    hfov_deg: 90\n    fov: 3\n")
                .rfind("run.yaml:4: unknown key 'fov' in camera", 0),
            0u);
  EXPECT_EQ(yamlError("cameras:\n  - name: a\n    width: 64\n")
                .rfind("run.yaml:2: camera 'a': expected hfov_deg, or fx and fy", 0),
            0u);
  EXPECT_EQ(yamlError("cameras:\n  - {name: a, hfov_deg: 90, min_range: 5, max_range: 1}\n")
                .rfind("run.yaml:2: camera 'a': expected 0 <= min_range < max_range", 0),
            0u);
  EXPECT_EQ(yamlError("cameras:\n  - {name: a, hfov_deg: 90}\n  - {name: a, hfov_deg: 90}\n")
                .rfind("run.yaml:3: camera name 'a' is used twice", 0),
            0u);
  EXPECT_EQ(yamlError("{preset: M1, cameras: []}").rfind("run.yaml:1: give a rig", 0), 0u);
  EXPECT_EQ(yamlError("rig: 3").rfind("run.yaml:1: unknown key 'rig' in rig", 0), 0u);
  // A caller's "file:line" gives way to the offending node's own line; "--set" has no lines.
  const auto error = [](const std::string& text, const std::string& where) {
    try {
      rigFromYaml(YAML::Load(text), where);
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_EQ(error("\ncameras:\n  - {name: a}\n", "run.yaml:7").rfind("run.yaml:3: camera 'a'", 0),
            0u);
  EXPECT_EQ(error("M9", "--set rig").rfind("--set rig: unknown rig preset 'M9'", 0), 0u);
}

}  // namespace
}  // namespace nbv
