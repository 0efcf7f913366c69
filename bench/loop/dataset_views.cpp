#include "loop/dataset_views.h"

#include <embree3/rtcore.h>
#include <nbv/services.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

namespace nbv {
namespace {

constexpr double kDeg = M_PI / 180.0;
constexpr int kRandomTries = 20000;

// Room the route keeps from the workspace faces beyond the UAV radius.
constexpr double kMargin = 0.05;

double wrapDeg(double d) {
  d = std::fmod(d + 180.0, 360.0);
  if (d < 0) d += 360.0;
  return d - 180.0;
}

Bounds flyable(const SceneDescription& scene, double radius) {
  Bounds b = scene.workspace;
  const Vec3 inset = Vec3::Constant(radius + kMargin);
  b.min += inset;
  b.max -= inset;
  for (int a = 0; a < 3; ++a)
    if (b.min[a] > b.max[a])
      b.min[a] = b.max[a] = 0.5 * (scene.workspace.min[a] + scene.workspace.max[a]);
  return b;
}

// Yaw toward the nearest point of the vessel's footprint; toward its centre from above it.
double yawFacing(const Vec3& p, const Bounds& target) {
  Eigen::Vector2d q = p.head<2>().cwiseMax(target.min.head<2>()).cwiseMin(target.max.head<2>());
  if ((q - p.head<2>()).norm() < 1e-6) q = 0.5 * (target.min + target.max).head<2>();
  const Eigen::Vector2d d = q - p.head<2>();
  return d.norm() < 1e-9 ? 0.0 : std::atan2(d.y(), d.x());
}

// The point at arc length s along the rectangle lo..hi (counter-clockwise from lo), and the unit
// outward normal there.
Eigen::Vector2d onRectangle(const Eigen::Vector2d& lo, const Eigen::Vector2d& hi, double s,
                            Eigen::Vector2d& outward) {
  const double w = hi.x() - lo.x(), h = hi.y() - lo.y();
  s = std::fmod(s, 2 * (w + h));
  if (s < 0) s += 2 * (w + h);
  if (s < w) {
    outward = {0, -1};
    return {lo.x() + s, lo.y()};
  }
  s -= w;
  if (s < h) {
    outward = {1, 0};
    return {hi.x(), lo.y() + s};
  }
  s -= h;
  if (s < w) {
    outward = {0, 1};
    return {hi.x() - s, hi.y()};
  }
  s -= w;
  outward = {-1, 0};
  return {lo.x(), hi.y() - s};
}

Pose randomPose(const Bounds& room, Rng& rng) {
  Pose pose;
  for (int a = 0; a < 3; ++a) pose.position[a] = rng.uniform(room.min[a], room.max[a]);
  pose.yaw = rng.uniform(-180.0, 180.0) * kDeg;
  return quantizePose(pose);
}

Pose freeRandomPose(const Bounds& room, const PoseChecker& checker, Rng& rng) {
  for (int i = 0; i < kRandomTries; ++i) {
    const Pose pose = randomPose(room, rng);
    if (checker.free(pose.position)) return pose;
  }
  throw std::runtime_error("no collision-free pose for a UAV of radius " +
                           std::to_string(checker.radius()) + " m found in the workspace after " +
                           std::to_string(kRandomTries) + " random tries");
}

// The route pose at arc length s, or a nearby free one: shifted along the route first (up to
// `slack`), then toward or away from the vessel.
std::optional<Pose> routePose(const Eigen::Vector2d& lo, const Eigen::Vector2d& hi, double s,
                              double z, double slack, const Bounds& room, const Bounds& vessel,
                              const PoseChecker& checker) {
  constexpr double kStep = 0.5;
  const int along = int(std::floor(slack / kStep));
  for (int n = 0; n <= 6; ++n) {
    const double dn = (n % 2 ? 1.0 : -1.0) * kStep * ((n + 1) / 2);
    for (int a = 0; a <= 2 * along; ++a) {
      const double ds = (a % 2 ? 1.0 : -1.0) * kStep * ((a + 1) / 2);
      Eigen::Vector2d outward;
      const Eigen::Vector2d xy = onRectangle(lo, hi, s + ds, outward) + dn * outward;
      Pose pose;
      pose.position = Vec3(xy.x(), xy.y(), z).cwiseMax(room.min).cwiseMin(room.max);
      pose.yaw = yawFacing(pose.position, vessel);
      pose = quantizePose(pose);
      if (checker.free(pose.position)) return pose;
    }
  }
  return std::nullopt;
}

}  // namespace

PoseChecker::PoseChecker(const SceneDescription& scene, const BulletWorld& referee,
                         const EmbreeScene& embree, double radius)
    : scene_(scene), referee_(referee), embree_(embree), radius_(radius) {}

bool PoseChecker::insideSolid(const Vec3& p) const {
  static const Vec3 kAxes[6] = {Vec3::UnitX(),  -Vec3::UnitX(), Vec3::UnitY(),
                                -Vec3::UnitY(), Vec3::UnitZ(),  -Vec3::UnitZ()};
  RTCIntersectContext context;
  rtcInitIntersectContext(&context);
  int back = 0;
  for (const Vec3& d : kAxes) {
    RTCRayHit rh{};
    rh.ray.org_x = float(p.x());
    rh.ray.org_y = float(p.y());
    rh.ray.org_z = float(p.z());
    rh.ray.dir_x = float(d.x());
    rh.ray.dir_y = float(d.y());
    rh.ray.dir_z = float(d.z());
    rh.ray.tnear = 0.0f;
    rh.ray.tfar = std::numeric_limits<float>::infinity();
    rh.ray.mask = ~0u;
    rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
    rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
    rtcIntersect1(embree_.handle(), &context, &rh);
    if (rh.hit.geomID == RTC_INVALID_GEOMETRY_ID) continue;
    // The normal from our own vertex order, so the test does not hang on Embree's convention.
    const TriangleMesh& mesh = scene_.meshes[embree_.meshOf(rh.hit.geomID)];
    const Eigen::Vector3i& t = mesh.triangles[rh.hit.primID];
    const Eigen::Vector3f n = (mesh.vertices[t[1]] - mesh.vertices[t[0]])
                                  .cross(mesh.vertices[t[2]] - mesh.vertices[t[0]]);
    if (n.cast<double>().dot(d) > 0.0) ++back;
  }
  return back >= 4;
}

std::optional<Bounds> vesselBounds(const SceneDescription& scene) {
  const int vessel = scene.classes.find("Vessel");
  std::optional<Bounds> box;
  for (const TriangleMesh& mesh : scene.meshes) {
    if (vessel < 0 || mesh.class_id != vessel) continue;
    for (const auto& v : mesh.vertices) {
      const Vec3 p = v.cast<double>();
      if (!box) box = Bounds{p, p};
      box->min = box->min.cwiseMin(p);
      box->max = box->max.cwiseMax(p);
    }
  }
  return box;
}

Pose quantizePose(const Pose& pose) {
  Pose q;
  for (int a = 0; a < 3; ++a) q.position[a] = std::round(pose.position[a] * 1000.0) / 1000.0;
  q.yaw = std::round(wrapDeg(pose.yaw / kDeg) * 100.0) / 100.0 * kDeg;
  return q;
}

std::vector<DatasetView> sampleDatasetViews(const SceneDescription& scene,
                                            const PoseChecker& checker,
                                            const ViewSamplingOptions& options) {
  if (options.views < 1) throw std::invalid_argument("dataset views must be >= 1");
  const Bounds room = flyable(scene, checker.radius());
  // Without a vessel the route circles the middle half of the workspace.
  const Bounds vessel = vesselBounds(scene).value_or(
      Bounds{0.75 * room.min + 0.25 * room.max, 0.25 * room.min + 0.75 * room.max});
  Rng rng(deriveSeed(options.seed, "dataset/views"));

  // The route runs halfway between the vessel's footprint and the workspace faces.
  const Eigen::Vector2d lo = (0.5 * (vessel.min + room.min)).head<2>().cwiseMax(room.min.head<2>());
  const Eigen::Vector2d hi =
      (0.5 * (vessel.max + room.max)).head<2>().cwiseMin(room.max.head<2>()).cwiseMax(lo);
  const double perimeter = 2.0 * ((hi - lo).x() + (hi - lo).y());

  const int route = options.views - options.views / 2;
  const int levels = std::max(1, std::min(options.route_levels, route));
  std::vector<DatasetView> views;
  views.reserve(options.views);
  for (int l = 0; l < levels; ++l) {
    const int n = route / levels + (l < route % levels ? 1 : 0);
    const double z = room.min.z() + (room.max.z() - room.min.z()) * (l + 1) / (levels + 1);
    const double spacing = perimeter / std::max(1, n);
    for (int i = 0; i < n; ++i) {
      // Levels start at different points so their views do not stack above each other.
      const double s = (i + double(l + 1) / (levels + 1)) * spacing;
      if (auto pose = routePose(lo, hi, s, z, std::min(0.45 * spacing, 5.0), room, vessel, checker))
        views.push_back({*pose, true});
      else
        views.push_back({freeRandomPose(room, checker, rng), false});
    }
  }
  while (int(views.size()) < options.views)
    views.push_back({freeRandomPose(room, checker, rng), false});
  return views;
}

}  // namespace nbv
