// Camera rigs: presets M1 (front), M3 (front, left, right), M5 (+ back, bottom) and free lists
// from YAML. Cameras use OpenCV's frame (x right, y down, z forward); the body frame is x forward,
// y left, z up.
#pragma once

#include <yaml-cpp/yaml.h>

#include <string>

#include <nbv/types.h>

namespace nbv {

// "M1", "M3" or "M5". Throws std::invalid_argument naming the known presets otherwise.
Rig rigPreset(const std::string& name);

// A rig node is either a preset name (scalar) or {preset: M3} or {cameras: [...]} with per-camera
// name, width, height, hfov_deg (or fx fy cx cy), min_range, max_range, position [x,y,z] in the
// body frame and yaw_deg / pitch_deg of the optical axis. `where` prefixes error messages.
Rig rigFromYaml(const YAML::Node& node, const std::string& where);

// The body-frame rotation that makes a camera look along body +x (forward), before yaw/pitch.
Transform cameraLookingForward(const Vec3& position_body, double yaw_rad, double pitch_rad);

// Intrinsics from a horizontal field of view.
CameraIntrinsics intrinsicsFromFov(int width, int height, double hfov_rad, double min_range,
                                   double max_range);

}  // namespace nbv
