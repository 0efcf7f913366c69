// nbv-bench plugin SDK: services the host hands to plugins at configure time.
// Plugins never own the map or the world; they see them through these read-only views.
#pragma once

#include <cmath>
#include <cstdint>
#include <functional>
#include <span>
#include <string>
#include <string_view>

#include "types.h"

namespace nbv {

// A seeded random source with in-house distributions (standard library distributions differ
// between implementations; ours give the same numbers everywhere). xoshiro256** seeded through
// splitmix64.
class Rng {
 public:
  explicit Rng(std::uint64_t seed = 0) { reseed(seed); }
  void reseed(std::uint64_t seed) {
    for (auto& s : s_) s = splitmix(seed);
  }
  std::uint64_t next() {
    const std::uint64_t result = rotl(s_[1] * 5, 7) * 9;
    const std::uint64_t t = s_[1] << 17;
    s_[2] ^= s_[0];
    s_[3] ^= s_[1];
    s_[1] ^= s_[2];
    s_[0] ^= s_[3];
    s_[2] ^= t;
    s_[3] = rotl(s_[3], 45);
    return result;
  }
  double uniform() { return double(next() >> 11) * 0x1.0p-53; }  // [0, 1)
  double uniform(double a, double b) { return a + (b - a) * uniform(); }
  // Integer in [0, n), unbiased by rejection.
  std::uint64_t below(std::uint64_t n) {
    if (n == 0) return 0;
    const std::uint64_t limit = ~std::uint64_t(0) - (~std::uint64_t(0) % n);
    std::uint64_t x;
    do x = next();
    while (x >= limit);
    return x % n;
  }
  double normal() {  // Box-Muller, one value per call
    double u1 = uniform();
    while (u1 <= 0.0) u1 = uniform();
    const double u2 = uniform();
    return std::sqrt(-2.0 * std::log(u1)) * std::cos(6.283185307179586 * u2);
  }

  static std::uint64_t splitmix(std::uint64_t& x) {
    std::uint64_t z = (x += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
  }

 private:
  static std::uint64_t rotl(std::uint64_t x, int k) { return (x << k) | (x >> (64 - k)); }
  std::uint64_t s_[4];
};

// Derive an independent seed from a base seed and a label (FNV-1a of the label, mixed).
inline std::uint64_t deriveSeed(std::uint64_t base, std::string_view label) {
  std::uint64_t h = 1469598103934665603ull;
  for (unsigned char c : label) h = (h ^ c) * 1099511628211ull;
  std::uint64_t x = base ^ h;
  return Rng::splitmix(x);
}

enum class LogLevel { kDebug, kInfo, kWarning, kError };

class NBV_SDK_API Logger {
 public:
  virtual ~Logger() = default;
  virtual void log(LogLevel level, std::string_view message) = 0;
};

// Read-only view of the semantic map.
class NBV_SDK_API MapView {
 public:
  virtual ~MapView() = default;
  virtual double resolution() const = 0;
  virtual const ClassSet& classes() const = 0;
  virtual Bounds workspace() const = 0;
  // Changes whenever the map changes, so callers can cache.
  virtual std::uint64_t revision() const = 0;
  // States of the voxels containing each point.
  virtual void query(std::span<const Vec3> points, std::span<VoxelState> out) const = 0;
  // Class distribution (classes().size() values) of the voxel containing p; false and a uniform
  // distribution when the voxel was never observed.
  virtual bool classProbabilities(const Vec3& p, std::span<float> out) const = 0;
  // Visits the voxels a ray from `origin` to `end` crosses, in order (OctoMap's traversal),
  // starting with the origin's voxel. The visitor gets the voxel centre and state and returns
  // false to stop. Returns the number of voxels visited.
  using RayVisitor = std::function<bool(const Vec3& centre, const VoxelState& state)>;
  virtual std::size_t traverse(const Vec3& origin, const Vec3& end,
                               const RayVisitor& visit) const = 0;
};

struct CollisionOptions {
  double radius = 0.6;              // UAV bounding sphere, metres
  bool unknown_is_obstacle = true;  // the safe default: fly only through known free space
  Vec3 bubble_centre = Vec3::Zero();
  double bubble_radius = 0.0;  // unknown space inside this ball counts as free
};

// Collision checks against the map (never the ground truth).
class NBV_SDK_API CollisionChecker {
 public:
  virtual ~CollisionChecker() = default;
  virtual bool pointFree(const Vec3& p, const CollisionOptions& options) const = 0;
  virtual bool segmentFree(const Vec3& a, const Vec3& b, const CollisionOptions& options) const = 0;
};

// The options a planner starts a step with: the UAV sphere, unknown space blocked. Unknown space
// counts as blocked, so at the start (and whenever the UAV's own surroundings are not known free,
// e.g. under a rig with no downward camera) nothing could move; only then is unknown space within
// `bubble_radius` of the UAV treated as free. `bubble` says whether that was needed.
inline CollisionOptions planningCollisionOptions(const CollisionChecker& checker,
                                                 const Vec3& position, double radius,
                                                 double bubble_radius, bool* bubble = nullptr) {
  CollisionOptions o;
  o.radius = radius;
  o.unknown_is_obstacle = true;
  const bool need = !checker.pointFree(position, o);
  if (need) {
    o.bubble_centre = position;
    o.bubble_radius = bubble_radius;
  }
  if (bubble) *bubble = need;
  return o;
}

struct ViewGainOptions {
  double max_range = 0.0;  // metres; 0 = each camera's own max range
};

// One viewpoint of a batch: the rig's gain at `position` for each yaw in `yaws`, written to
// `gains` (the same length).
struct ViewQuery {
  Vec3 position;
  std::span<const double> yaws;
  std::span<double> gains;
};

// The gain of a viewpoint: the configured gain function summed over the voxels the rig would
// see from there (rays stop at occupied voxels, honour field of view and range).
class NBV_SDK_API ViewGain {
 public:
  virtual ~ViewGain() = default;
  // Gain of the rig at `position` for each yaw in `yaws`; `gains` has the same length.
  virtual void evaluate(const Vec3& position, std::span<const double> yaws,
                        std::span<double> gains, const ViewGainOptions& options) const = 0;
  // The gains of many viewpoints at once: exactly what evaluate() gives for each of them. This
  // default evaluates them in order on the calling thread; the bench's evaluator spreads them over
  // its worker threads (the numbers do not depend on how).
  virtual void evaluateBatch(std::span<const ViewQuery> queries,
                             const ViewGainOptions& options) const {
    for (const ViewQuery& q : queries) evaluate(q.position, q.yaws, q.gains, options);
  }
};

struct Services {
  const ClassSet* classes = nullptr;
  const Rig* rig = nullptr;
  const MapView* map = nullptr;
  const CollisionChecker* collision = nullptr;
  const ViewGain* view_gain = nullptr;
  Logger* logger = nullptr;
  Bounds workspace;
  double map_resolution = 0.4;
  std::uint64_t seed = 0;  // this plugin instance's own seed, derived by the host from the run's
};

}  // namespace nbv
