// Camera rigs. The presets follow the paper's drone (section 4.2/4.4): a ZED 2 at the front and
// ZED minis on the sides, back and bottom, all delivering the segmenter's 512 x 288 input.
// Numbers from Stereolabs' datasheets:
//   ZED 2    : 110 deg horizontal field of view, depth range 0.3-20 m;
//   ZED mini :  90 deg horizontal field of view, depth range 0.1-15 m.
// Pixels are square (fx = fy), so the vertical field of view follows from the 16:9 image:
// 77.5 deg for the front camera, 58.7 deg for the others (datasheets: 70 and 60).
// Mounting (body frame x forward, y left, z up), the DJI F450 frame's arms being about 0.15 m:
//   front (+0.15, 0, 0) yaw 0;  left (0, +0.15, 0) yaw +90;  right (0, -0.15, 0) yaw -90;
//   back (-0.15, 0, 0) yaw 180;  bottom (0, 0, -0.1) pitch -90 (looking down, image top forward).
#include "render/rig.h"

#include <Eigen/Geometry>
#include <cmath>
#include <set>
#include <stdexcept>

namespace nbv {
namespace {

constexpr double kDeg = M_PI / 180.0;
constexpr int kWidth = 512;
constexpr int kHeight = 288;

Camera zed2(const std::string& name, const Vec3& position, double yaw_deg, double pitch_deg) {
  return {name, intrinsicsFromFov(kWidth, kHeight, 110.0 * kDeg, 0.3, 20.0),
          cameraLookingForward(position, yaw_deg * kDeg, pitch_deg * kDeg)};
}

Camera zedMini(const std::string& name, const Vec3& position, double yaw_deg, double pitch_deg) {
  return {name, intrinsicsFromFov(kWidth, kHeight, 90.0 * kDeg, 0.1, 15.0),
          cameraLookingForward(position, yaw_deg * kDeg, pitch_deg * kDeg)};
}

// `where` is the file name; callers that pass "file:line" get that line replaced by the line of
// the offending node, and a "--set key" origin gets no line at all.
[[noreturn]] void fail(const std::string& where, const YAML::Node& at, const std::string& what) {
  const YAML::Mark m = at.Mark();
  std::string message = where;
  const std::size_t colon = message.find_last_of(':');
  if (colon != std::string::npos && colon + 1 < message.size() &&
      message.find_first_not_of("0123456789", colon + 1) == std::string::npos)
    message.erase(colon);
  if (m.line >= 0 && message.rfind("--set ", 0) != 0)
    message.append(":").append(std::to_string(m.line + 1));
  message.append(": ").append(what);
  throw std::invalid_argument(message);
}

void checkKeys(const std::string& where, const YAML::Node& node, const std::string& what,
               const std::set<std::string>& allowed) {
  for (const auto& kv : node) {
    if (allowed.count(kv.first.Scalar())) continue;
    std::string list;
    for (const auto& k : allowed) list += (list.empty() ? "" : ", ") + k;
    fail(where, kv.first,
         "unknown key '" + kv.first.Scalar() + "' in " + what + "; expected one of " + list);
  }
}

double number(const std::string& where, const YAML::Node& n, const std::string& key) {
  if (n.IsScalar()) {
    try {
      const double v = n.as<double>();
      if (std::isfinite(v)) return v;
    } catch (const YAML::Exception&) {
    }
  }
  fail(where, n, "'" + key + "' must be a finite number");
}

Camera cameraFromYaml(const YAML::Node& node, const std::string& where, int index) {
  if (!node.IsMap()) fail(where, node, "a camera must be a map");
  checkKeys(where, node, "camera",
            {"name", "width", "height", "hfov_deg", "fx", "fy", "cx", "cy", "min_range",
             "max_range", "position", "yaw_deg", "pitch_deg"});
  const auto num = [&](const char* key, double fallback) {
    return node[key] ? number(where, node[key], key) : fallback;
  };
  Camera cam;
  cam.name = node["name"] ? node["name"].Scalar() : "camera" + std::to_string(index);
  const double w = num("width", kWidth), h = num("height", kHeight);
  if (w < 1 || h < 1 || w != std::floor(w) || h != std::floor(h))
    fail(where, node, "camera '" + cam.name + "': width and height must be positive integers");
  const double min_range = num("min_range", 0.2), max_range = num("max_range", 20.0);
  if (!(min_range >= 0.0 && max_range > min_range))
    fail(where, node, "camera '" + cam.name + "': expected 0 <= min_range < max_range");
  if (node["hfov_deg"]) {
    if (node["fx"] || node["fy"])
      fail(where, node, "camera '" + cam.name + "': give hfov_deg or fx/fy, not both");
    const double fov = num("hfov_deg", 0.0);
    if (!(fov > 0.0 && fov < 180.0))
      fail(where, node["hfov_deg"], "'hfov_deg' must lie in (0, 180)");
    cam.intrinsics = intrinsicsFromFov(int(w), int(h), fov * kDeg, min_range, max_range);
  } else if (node["fx"] && node["fy"]) {
    cam.intrinsics.width = int(w);
    cam.intrinsics.height = int(h);
    cam.intrinsics.fx = num("fx", 0.0);
    cam.intrinsics.fy = num("fy", 0.0);
    cam.intrinsics.cx = num("cx", w / 2);
    cam.intrinsics.cy = num("cy", h / 2);
    cam.intrinsics.min_range = min_range;
    cam.intrinsics.max_range = max_range;
    if (!(cam.intrinsics.fx > 0.0 && cam.intrinsics.fy > 0.0))
      fail(where, node, "camera '" + cam.name + "': fx and fy must be > 0");
  } else {
    fail(where, node, "camera '" + cam.name + "': expected hfov_deg, or fx and fy");
  }
  Vec3 position = Vec3::Zero();
  if (const YAML::Node p = node["position"]) {
    if (!p.IsSequence() || p.size() != 3)
      fail(where, p, "'position' must be a list of 3 numbers (body frame, metres)");
    position = Vec3(number(where, p[0], "position"), number(where, p[1], "position"),
                    number(where, p[2], "position"));
  }
  cam.body_T_camera =
      cameraLookingForward(position, num("yaw_deg", 0.0) * kDeg, num("pitch_deg", 0.0) * kDeg);
  return cam;
}

}  // namespace

Transform cameraLookingForward(const Vec3& position_body, double yaw_rad, double pitch_rad) {
  // Columns: the camera's x (right), y (down), z (optical axis) in the body frame when the camera
  // looks forward: right = -y_body, down = -z_body, forward = +x_body.
  Eigen::Matrix3d forward;
  forward << 0, 0, 1,  //
      -1, 0, 0,        //
      0, -1, 0;
  // Positive pitch looks up, i.e. a rotation about body y by -pitch.
  const Eigen::Matrix3d r =
      (Eigen::AngleAxisd(yaw_rad, Vec3::UnitZ()) * Eigen::AngleAxisd(-pitch_rad, Vec3::UnitY()))
          .toRotationMatrix() *
      forward;
  Transform t = Transform::Identity();
  t.linear() = r;
  t.translation() = position_body;
  return t;
}

CameraIntrinsics intrinsicsFromFov(int width, int height, double hfov_rad, double min_range,
                                   double max_range) {
  CameraIntrinsics k;
  k.width = width;
  k.height = height;
  k.fx = k.fy = 0.5 * width / std::tan(0.5 * hfov_rad);
  k.cx = 0.5 * width;
  k.cy = 0.5 * height;
  k.min_range = min_range;
  k.max_range = max_range;
  return k;
}

Rig rigPreset(const std::string& name) {
  Rig rig;
  rig.name = name;
  if (name != "M1" && name != "M3" && name != "M5")
    throw std::invalid_argument("unknown rig preset '" + name + "'; expected M1, M3 or M5");
  rig.cameras.push_back(zed2("front", Vec3(0.15, 0, 0), 0, 0));
  if (name == "M1") return rig;
  rig.cameras.push_back(zedMini("left", Vec3(0, 0.15, 0), 90, 0));
  rig.cameras.push_back(zedMini("right", Vec3(0, -0.15, 0), -90, 0));
  if (name == "M3") return rig;
  rig.cameras.push_back(zedMini("back", Vec3(-0.15, 0, 0), 180, 0));
  rig.cameras.push_back(zedMini("bottom", Vec3(0, 0, -0.1), 0, -90));
  return rig;
}

Rig rigFromYaml(const YAML::Node& node, const std::string& where) {
  const auto preset = [&](const YAML::Node& n) {
    try {
      return rigPreset(n.Scalar());
    } catch (const std::invalid_argument& e) {
      fail(where, n, e.what());
    }
  };
  if (node.IsScalar()) return preset(node);
  if (!node.IsMap()) fail(where, node, "a rig must be a preset name (M1, M3, M5) or a map");
  checkKeys(where, node, "rig", {"name", "preset", "cameras"});
  if (node["preset"]) {
    if (node["cameras"]) fail(where, node, "give a rig 'preset' or 'cameras', not both");
    Rig rig = preset(node["preset"]);
    if (node["name"]) rig.name = node["name"].Scalar();
    return rig;
  }
  const YAML::Node cams = node["cameras"];
  if (!cams || !cams.IsSequence() || cams.size() == 0)
    fail(where, node, "a rig needs 'preset: M1|M3|M5' or a non-empty 'cameras' list");
  Rig rig;
  rig.name = node["name"] ? node["name"].Scalar() : "custom";
  std::set<std::string> names;
  for (std::size_t i = 0; i < cams.size(); ++i) {
    rig.cameras.push_back(cameraFromYaml(cams[i], where, int(i)));
    if (!names.insert(rig.cameras.back().name).second)
      fail(where, cams[i], "camera name '" + rig.cameras.back().name + "' is used twice");
  }
  return rig;
}

}  // namespace nbv
