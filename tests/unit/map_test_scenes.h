// Small cameras, yaw sets and synthetic scans shared by the map tests (view gain, semantic bias,
// collision): the same helpers everywhere so each test states only what it is about.
#pragma once

#include <Eigen/Geometry>
#include <numbers>
#include <span>
#include <string>
#include <vector>

#include "map/semantic_map.h"

namespace nbv::test {

// 80 x 48 pixels, f = 60 (about 67 x 44 degrees), principal point at the centre.
inline CameraIntrinsics smallIntrinsics(double max_range) {
  CameraIntrinsics k;
  k.width = 80;
  k.height = 48;
  k.fx = k.fy = 60.0;
  k.cx = 40.0;
  k.cy = 24.0;
  k.max_range = max_range;
  return k;
}

// A camera looking along body +x, turned by `azimuth` about z and pitched down by `pitch`
// (radians), at `offset` in the body frame. Camera x right, y down, z forward.
inline Camera bodyCamera(const std::string& name, const CameraIntrinsics& k, double azimuth = 0.0,
                         const Vec3& offset = Vec3::Zero(), double pitch = 0.0) {
  Camera c;
  c.name = name;
  c.intrinsics = k;
  Eigen::Matrix3d r;  // camera x, y, z -> body -y, -z, +x
  r.col(0) = Vec3(0, -1, 0);
  r.col(1) = Vec3(0, 0, -1);
  r.col(2) = Vec3(1, 0, 0);
  c.body_T_camera = Transform::Identity();
  c.body_T_camera.linear() = Eigen::AngleAxisd(azimuth, Vec3::UnitZ()).toRotationMatrix() *
                             Eigen::AngleAxisd(-pitch, Vec3::UnitY()).toRotationMatrix() * r;
  c.body_T_camera.translation() = offset;
  return c;
}

// Front, left and right cameras (small intrinsics), `offset` metres from the body centre.
inline Rig rig3(double offset, double max_range) {
  Rig rig;
  rig.name = "custom";
  const double q = std::numbers::pi / 2;
  const CameraIntrinsics k = smallIntrinsics(max_range);
  rig.cameras = {bodyCamera("front", k, 0.0, Vec3(offset, 0, 0)),
                 bodyCamera("left", k, q, Vec3(0, offset, 0)),
                 bodyCamera("right", k, -q, Vec3(0, -offset, 0))};
  return rig;
}

// n yaws evenly spaced from -pi.
inline std::vector<double> yawSet(int n) {
  std::vector<double> yaws;
  for (int i = 0; i < n; ++i) yaws.push_back(-std::numbers::pi + 2 * std::numbers::pi * i / n);
  return yaws;
}

// One scan from `origin`: every endpoint with the same hit log-odds, no range cut.
inline void insertPoints(SemanticMap& map, const Vec3& origin,
                         std::span<const Eigen::Vector3f> endpoints, float hit_log_odds = 2.0f,
                         std::span<const float> class_probs = {}) {
  const std::vector<float> hits(endpoints.size(), hit_log_odds);
  ScanInput scan;
  scan.origin = origin;
  scan.endpoints = endpoints;
  scan.hit_log_odds = hits;
  scan.class_probs = class_probs;
  scan.max_range = 50.0;
  InverseModel model;
  model.name = "test";
  map.insertScan(scan, model);
}

// A wall at x = 2.2 (y, z within +-2 and +-1.5 m) and a pillar at (-1.5, 1.5).
inline std::vector<Eigen::Vector3f> wallAndPillar() {
  std::vector<Eigen::Vector3f> endpoints;
  for (int iy = -20; iy <= 20; ++iy)
    for (int iz = -15; iz <= 15; ++iz) endpoints.emplace_back(2.2f, 0.1f * iy, 0.1f * iz);
  for (int iz = -15; iz <= 15; ++iz)
    for (int a = 0; a < 8; ++a)
      endpoints.emplace_back(-1.5f + 0.1f * (a % 3), 1.5f + 0.1f * (a / 3), 0.1f * iz);
  return endpoints;
}

}  // namespace nbv::test
