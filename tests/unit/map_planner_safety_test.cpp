// Planner safety on real maps (SemanticMap, MapCollisionChecker, SemanticMapView), for both
// planners, over 50 seeds: a room with random boxes is scanned from two random points with a
// limited range, leaving occupied surfaces, free space, shadows and unknown space beyond range.
// Starting in known free space, every edge either planner returns over several steps stays in the
// workspace and is free for the UAV sphere (unknown is an obstacle, no bubble) at every point of a
// fine sampling, by the checker's own sphere test.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include "map/map_collision.h"
#include "map/map_view.h"
#include "map/semantic_map.h"
#include "plugins/planners/frontier/frontier_explorer.h"
#include "plugins/planners/rrt_nbv/rrt_explorer.h"

namespace nbv {
namespace {

const Bounds kRoom{Vec3(0, 0, 0), Vec3(12, 8, 4)};
constexpr double kRange = 6.0;  // scan range: the far end of the room stays unknown

// Entry distance of the ray into the box, infinity when it misses.
double rayBox(const Vec3& o, const Vec3& d, const Bounds& b) {
  double t0 = 0.0, t1 = std::numeric_limits<double>::infinity();
  for (int i = 0; i < 3; ++i) {
    if (std::abs(d[i]) < 1e-12) {
      if (o[i] < b.min[i] || o[i] > b.max[i]) return t1;
      continue;
    }
    double a = (b.min[i] - o[i]) / d[i], c = (b.max[i] - o[i]) / d[i];
    if (a > c) std::swap(a, c);
    t0 = std::max(t0, a);
    t1 = std::min(t1, c);
    if (t0 > t1) return std::numeric_limits<double>::infinity();
  }
  return t0;
}

// Exit distance from inside the room.
double rayRoomExit(const Vec3& o, const Vec3& d) {
  double t = std::numeric_limits<double>::infinity();
  for (int i = 0; i < 3; ++i) {
    if (d[i] > 1e-12) t = std::min(t, (kRoom.max[i] - o[i]) / d[i]);
    if (d[i] < -1e-12) t = std::min(t, (kRoom.min[i] - o[i]) / d[i]);
  }
  return t;
}

struct Scene {
  std::vector<Bounds> boxes;
  std::vector<Vec3> origins;
};

bool clearOf(const Vec3& p, const std::vector<Bounds>& boxes, double margin) {
  for (const Bounds& b : boxes)
    if ((p.array() > b.min.array() - margin).all() && (p.array() < b.max.array() + margin).all())
      return false;
  return true;
}

Scene makeScene(std::uint64_t seed) {
  Rng rng(seed);
  Scene s;
  const int n = 2 + int(rng.below(3));
  for (int i = 0; i < n; ++i) {
    const Vec3 size(rng.uniform(0.8, 2.5), rng.uniform(0.8, 2.5), rng.uniform(1.0, 4.0));
    const Vec3 lo(rng.uniform(1.0, 11.0 - size.x()), rng.uniform(0.0, 8.0 - size.y()), 0.0);
    s.boxes.push_back(Bounds{lo, lo + size});
  }
  while (s.origins.size() < 2) {
    const Vec3 p(rng.uniform(1.5, 10.5), rng.uniform(1.5, 6.5), rng.uniform(1.5, 2.5));
    if (clearOf(p, s.boxes, 1.5)) s.origins.push_back(p);
  }
  return s;
}

void scan(SemanticMap& map, const Scene& scene, const Vec3& origin) {
  std::vector<Eigen::Vector3f> endpoints;
  constexpr int kAz = 180, kEl = 90;
  for (int i = 0; i < kAz; ++i)
    for (int j = 0; j < kEl; ++j) {
      const double az = 2.0 * M_PI * (i + 0.5) / kAz, el = M_PI * ((j + 0.5) / kEl - 0.5);
      const Vec3 d(std::cos(el) * std::cos(az), std::cos(el) * std::sin(az), std::sin(el));
      double t = rayRoomExit(origin, d);
      for (const Bounds& b : scene.boxes) t = std::min(t, rayBox(origin, d, b));
      endpoints.push_back((origin + d * t).cast<float>());
    }
  const std::vector<float> hits(endpoints.size(), float(std::log(9.0)));
  ScanInput in;
  in.origin = origin;
  in.endpoints = endpoints;
  in.hit_log_odds = hits;
  in.max_range = kRange;
  InverseModel model;
  model.name = "test";
  map.insertScan(in, model);
}

// Gain = unknown voxels on a 1 m lattice around the position: some gain wherever unknown space
// is near, which is all the RRT needs to choose branches.
class UnknownNearby : public ViewGain {
 public:
  explicit UnknownNearby(const MapView& map) : map_(map) {}
  void evaluate(const Vec3& p, std::span<const double> yaws, std::span<double> gains,
                const ViewGainOptions&) const override {
    std::vector<Vec3> pts;
    for (int x = -2; x <= 2; ++x)
      for (int y = -2; y <= 2; ++y)
        for (int z = -2; z <= 2; ++z) pts.push_back(p + Vec3(x, y, z));
    std::vector<VoxelState> st(pts.size());
    map_.query(pts, st);
    double g = 0.0;
    for (const auto& s : st) g += s.occupancy == Occupancy::kUnknown;
    for (std::size_t i = 0; i < yaws.size(); ++i) gains[i] = g + 0.01 * std::cos(yaws[i]);
  }

 private:
  const MapView& map_;
};

class PlannerSafety : public ::testing::TestWithParam<int> {
 protected:
  PlannerSafety()
      : map_(MapConfig{0.4, 0.7f, 0.5f, ClassSet{{"a", "b"}, 0, -1}, 10.0f}),
        view_(map_, kRoom),
        checker_(map_),
        gain_(view_) {
    scene_ = makeScene(std::uint64_t(GetParam()));
    for (const Vec3& o : scene_.origins) scan(map_, scene_, o);
  }

  Services services() const {
    Services s;
    s.map = &view_;
    s.collision = &checker_;
    s.view_gain = &gain_;
    s.workspace = kRoom;
    s.map_resolution = 0.4;
    s.seed = std::uint64_t(GetParam()) * 7919u;
    return s;
  }

  // The edge a-b at 2 cm steps: inside the workspace and free by the checker's sphere test.
  ::testing::AssertionResult edgeSafe(const Vec3& a, const Vec3& b, double radius) const {
    CollisionOptions o;
    o.radius = radius;
    o.unknown_is_obstacle = true;
    const int n = std::max(1, int(std::ceil((b - a).norm() / 0.02)));
    for (int i = 0; i <= n; ++i) {
      const Vec3 p = a + (b - a) * (double(i) / n);
      if (!kRoom.contains(p))
        return ::testing::AssertionFailure() << "leaves the workspace at " << p.transpose();
      if (!checker_.pointFree(p, o))
        return ::testing::AssertionFailure() << "blocked on the map at " << p.transpose();
    }
    return ::testing::AssertionSuccess();
  }

  Scene scene_;
  SemanticMap map_;
  SemanticMapView view_;
  MapCollisionChecker checker_;
  UnknownNearby gain_;
};

constexpr int kSteps = 6;

TEST_P(PlannerSafety, RrtNbvEdgesStayInKnownFreeSpaceInsideTheWorkspace) {
  rrt::Settings settings;
  settings.orientation =
      GetParam() % 2 ? rrt::Orientation::kGreedyQuantized : rrt::Orientation::kUniform;
  rrt::Explorer explorer(settings, services());
  Pose pose{scene_.origins[0], 0.0};
  int moves = 0;
  for (int step = 0; step < kSteps; ++step) {
    const PlanResult r = explorer.plan(PlanRequest{pose, step, 0.0});
    ASSERT_FALSE(explorer.bubbleUsed()) << "the start is in known free space";
    if (r.status != PlanStatus::kOk) break;
    for (const Pose& next : r.path) {
      ASSERT_TRUE(edgeSafe(pose.position, next.position, settings.uav_radius)) << "step " << step;
      pose = next;
      ++moves;
    }
  }
  EXPECT_GT(moves, 0) << "the planner should have moved at least once";
}

TEST_P(PlannerSafety, FrontierEdgesStayInKnownFreeSpaceInsideTheWorkspace) {
  frontier::Settings settings;
  settings.yaw = GetParam() % 2 ? frontier::YawMode::kViewGain : frontier::YawMode::kLookAt;
  frontier::Explorer explorer(settings, services());
  Pose pose{scene_.origins[0], 0.0};
  int moves = 0;
  for (int step = 0; step < 3 * kSteps; ++step) {
    const PlanResult r = explorer.plan(PlanRequest{pose, step, 0.0});
    ASSERT_FALSE(explorer.bubbleUsed()) << "the start is in known free space";
    if (r.status != PlanStatus::kOk) {
      EXPECT_FALSE(r.reason.empty());
      break;
    }
    for (const Pose& next : r.path) {
      ASSERT_TRUE(edgeSafe(pose.position, next.position, settings.uav_radius)) << "step " << step;
      pose = next;
      ++moves;
    }
  }
  EXPECT_GT(moves, 0) << "the planner should have moved at least once";
}

INSTANTIATE_TEST_SUITE_P(Seeds, PlannerSafety, ::testing::Range(1, 51));

}  // namespace
}  // namespace nbv
