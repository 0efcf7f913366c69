#include "loop/frame_fusion.h"

#include <nbv/services.h>

#include <string>

namespace nbv {

void applyRigNoise(const SensorModel& sensor, const Rig& rig, std::uint64_t seed, int iteration,
                   std::vector<Frame>& frames) {
  for (std::size_t c = 0; c < frames.size(); ++c) {
    Frame& f = frames[c];
    Rng rng(deriveSeed(seed, "noise/" + std::to_string(iteration) + "/" + std::to_string(c)));
    sensor.applyNoise(rig.cameras[c], ImageView<float>{f.depth.data(), f.width, f.height, 1}, rng);
  }
}

ScanProjection cameraProjection(const CameraIntrinsics& k, const Transform& world_T_camera,
                                int stride) {
  ScanProjection p;
  p.camera_R_world = world_T_camera.rotation().transpose();
  p.fx = k.fx / stride, p.fy = k.fy / stride;
  p.cx = k.cx / stride, p.cy = k.cy / stride;
  p.width = (k.width + stride - 1) / stride;
  p.height = (k.height + stride - 1) / stride;
  return p;
}

void FrameFusion::segment(Segmenter& segmenter, const Camera& camera, const Frame& frame,
                          int num_classes) {
  probs_.assign(std::size_t(frame.width) * frame.height * num_classes, 0.0f);
  SegmenterInput in;
  in.camera = &camera;
  if (!frame.rgb.empty()) in.rgb = {frame.rgb.data(), frame.width, frame.height, 3};
  in.depth = {frame.depth.data(), frame.width, frame.height, 1};
  in.labels = {frame.labels.data(), frame.width, frame.height, 1};
  segmenter.segment(in, ProbabilityImage{probs_.data(), frame.width, frame.height, num_classes});
}

void FrameFusion::fuse(SemanticMap& map, const SensorModel& sensor, const InverseModel& inverse,
                       const Camera& camera, const Frame& frame, int stride) {
  const std::size_t npx = std::size_t(frame.width) * frame.height;
  const int K = npx ? int(probs_.size() / npx) : 0;  // the last segment()'s class count
  points_.clear();
  ranges_.clear();
  class_rows_.clear();
  for (int y = 0; y < frame.height; y += stride)
    for (int x = 0; x < frame.width; x += stride) {
      const std::size_t idx = std::size_t(y) * frame.width + x;
      const float d = frame.depth[idx];
      if (!(d > 0.0f)) continue;
      const Vec3 pc = pixelRay(camera.intrinsics, x, y) * double(d);
      points_.push_back((frame.world_T_camera * pc).cast<float>());
      ranges_.push_back(float(pc.norm()));
      for (int k = 0; k < K; ++k) class_rows_.push_back(probs_[std::size_t(k) * npx + idx]);
    }
  hit_log_odds_.resize(ranges_.size());
  sensor.hitLogOdds(ranges_, hit_log_odds_);
  ScanInput scan;
  scan.origin = frame.world_T_camera.translation();
  scan.endpoints = points_;
  scan.hit_log_odds = hit_log_odds_;
  scan.class_probs = class_rows_;
  scan.max_range = camera.intrinsics.max_range;
  const ScanProjection projection =
      cameraProjection(camera.intrinsics, frame.world_T_camera, stride);
  scan.projection = &projection;
  map.insertScan(scan, inverse);
}

}  // namespace nbv
