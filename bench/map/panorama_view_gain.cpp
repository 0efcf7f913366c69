#include "map/panorama_view_gain.h"

#include <algorithm>
#include <atomic>
#include <bitset>
#include <cmath>
#include <limits>
#include <numbers>
#include <stdexcept>
#include <string>

#include "map/gain_batch.h"
#include "map/voxel_walk.h"

namespace nbv {
namespace {

constexpr int kAzimuthBins = 360;
constexpr std::uint8_t kInWorkspace = 1;
constexpr std::uint8_t kNearCentre = 2;
// A ray passing within this fraction of a voxel edge of the voxel's centre makes the voxel count.
constexpr double kNearFraction = 0.25;
constexpr double kTwoPi = 2.0 * std::numbers::pi;

int azimuthBin(double azimuth) {
  const double turns = azimuth / kTwoPi;
  int bin = int(std::floor((turns - std::floor(turns)) * kAzimuthBins));
  return std::clamp(bin, 0, kAzimuthBins - 1);
}

// Open-addressing table from packed voxel key to a 32-bit index.
class KeyIndex {
 public:
  static constexpr std::uint64_t kEmpty = ~std::uint64_t(0);
  void clear(std::size_t min_slots = 1u << 14) {
    if (keys_.size() < min_slots) {
      keys_.assign(min_slots, kEmpty);
      values_.assign(min_slots, 0);
    } else {
      std::fill(keys_.begin(), keys_.end(), kEmpty);
    }
    size_ = 0;
  }
  // Pointer to the index stored for `key`, or null after remembering where to insert it.
  std::uint32_t* find(std::uint64_t key) {
    const std::size_t mask = keys_.size() - 1;
    std::size_t i = std::size_t((key * 0x9E3779B97F4A7C15ull) >> 23) & mask;
    while (keys_[i] != kEmpty) {
      if (keys_[i] == key) return &values_[i];
      i = (i + 1) & mask;
    }
    pending_ = i;
    return nullptr;
  }
  // Inserts after a failed find() of the same key.
  void insert(std::uint64_t key, std::uint32_t value) {
    keys_[pending_] = key;
    values_[pending_] = value;
    if (2 * ++size_ > keys_.size()) grow();
  }
  std::size_t size() const { return size_; }

 private:
  void grow() {
    std::vector<std::uint64_t> keys(keys_.size() * 2, kEmpty);
    std::vector<std::uint32_t> values(keys.size(), 0);
    keys.swap(keys_);
    values.swap(values_);
    for (std::size_t j = 0; j < keys.size(); ++j)
      if (keys[j] != kEmpty) {
        find(keys[j]);
        keys_[pending_] = keys[j];
        values_[pending_] = values[j];
      }
  }
  std::vector<std::uint64_t> keys_;
  std::vector<std::uint32_t> values_;
  std::size_t pending_ = 0;
  std::size_t size_ = 0;
};

// What one map revision knows about the voxels evaluations have touched: state and gain value.
struct VoxelCache {
  std::uint64_t owner = 0;
  std::uint64_t revision = ~std::uint64_t(0);
  KeyIndex index;
  std::vector<VoxelKey> keys;
  std::vector<VoxelState> states;
  std::vector<float> values;  // NaN until valued
};

}  // namespace

struct PanoramaViewGain::CameraInfo {
  Camera camera;
  std::bitset<kAzimuthBins> azimuths;  // body-frame azimuths its view reaches at yaw 0
};

struct PanoramaViewGain::Scratch {
  KeyIndex seen;                       // packed key -> index into reached
  std::vector<std::uint32_t> reached;  // indices into the voxel cache, every voxel reached
  std::vector<Vec3> reached_centres;
  std::vector<std::uint8_t> state;    // kInWorkspace | kNearCentre
  std::vector<std::uint32_t> voxels;  // indices into the voxel cache, counted ones only
  std::vector<Vec3> centres;
  GainInputs inputs;
  std::vector<float> values;
  std::vector<std::uint32_t> pending;
};

namespace {
VoxelCache& voxelCache() {
  thread_local VoxelCache cache;
  return cache;
}
}  // namespace

PanoramaViewGain::PanoramaViewGain(const SemanticMap& map, const Rig& rig, const GainFunction& gain,
                                   const Bounds& workspace, const PanoramaViewGainOptions& options)
    : map_(map), gain_(gain), workspace_(workspace), options_(options) {
  // Ids, not addresses, key the cache: a later evaluator at a reused address must start afresh.
  static std::atomic<std::uint64_t> next_id{1};
  id_ = next_id++;
  const double res = map.coder().resolution();
  step_ = options.angular_step > 0.0
              ? options.angular_step
              : 0.5 * res / (options.max_range > 0.0 ? options.max_range : 8.0);
  double e_min = std::numbers::pi / 2, e_max = -std::numbers::pi / 2;
  for (const Camera& camera : rig.cameras) {
    const CameraIntrinsics& k = camera.intrinsics;
    if (k.width <= 0 || k.height <= 0 || !(k.fx > 0.0) || !(k.fy > 0.0))
      throw std::invalid_argument("PanoramaViewGain: camera '" + camera.name +
                                  "' needs positive width, height, fx and fy");
    CameraInfo info;
    info.camera = camera;
    const Eigen::Matrix3d r = camera.body_T_camera.linear();
    // Sample the image densely enough that no azimuth bin (1 degree) or elevation step is skipped.
    const int sx = std::max(1, int(std::floor(0.5 * k.fx * std::numbers::pi / 180.0)));
    const int sy = std::max(1, int(std::floor(0.5 * k.fy * std::numbers::pi / 180.0)));
    auto sample = [&](double x, double y) {
      const Vec3 d = (r * Vec3((x - k.cx) / k.fx, (y - k.cy) / k.fy, 1.0)).normalized();
      const double e = std::asin(std::clamp(d.z(), -1.0, 1.0));
      e_min = std::min(e_min, e);
      e_max = std::max(e_max, e);
      const int bin = azimuthBin(std::atan2(d.y(), d.x()));
      for (int m = -2; m <= 2; ++m) info.azimuths.set((bin + m + kAzimuthBins) % kAzimuthBins);
    };
    for (int y = 0; y <= k.height; y += sy) {
      for (int x = 0; x <= k.width; x += sx) sample(x, y);
      sample(k.width, y);
    }
    for (int x = 0; x <= k.width; x += sx) sample(x, k.height);
    sample(k.width, k.height);
    // A camera that sees a pole sees every azimuth near it.
    for (double z : {-1.0, 1.0}) {
      const Vec3 c = r.transpose() * Vec3(0, 0, z);
      if (c.z() > 0.0) {
        const double u = k.fx * c.x() / c.z() + k.cx, v = k.fy * c.y() / c.z() + k.cy;
        if (u >= 0 && u <= k.width && v >= 0 && v <= k.height) {
          info.azimuths.set();
          (z < 0 ? e_min : e_max) = z * std::numbers::pi / 2;
        }
      }
    }
    cameras_.push_back(std::move(info));
  }
  if (cameras_.empty()) return;
  e_min = std::max(-std::numbers::pi / 2, e_min - step_);
  e_max = std::min(std::numbers::pi / 2, e_max + step_);
  const int n_rows = std::max(1, int(std::ceil((e_max - e_min) / step_)) + 1);
  for (int i = 0; i < n_rows; ++i) {
    const double e = n_rows == 1 ? e_min : e_min + (e_max - e_min) * i / (n_rows - 1);
    Row row{std::cos(e), std::sin(e), 1};
    row.columns = std::max(1, int(std::ceil(kTwoPi * row.cos_e / step_)));
    rows_.push_back(row);
  }
}

PanoramaViewGain::~PanoramaViewGain() = default;

std::size_t PanoramaViewGain::panoramaRays() const {
  std::size_t n = 0;
  for (const Row& r : rows_) n += std::size_t(r.columns);
  return n;
}

double PanoramaViewGain::rangeFor(const CameraInfo& camera, const ViewGainOptions& options) const {
  double range = camera.camera.intrinsics.max_range;
  if (options_.max_range > 0.0) range = std::min(range, options_.max_range);
  if (options.max_range > 0.0) range = std::min(range, options.max_range);
  return range;
}

void PanoramaViewGain::cast(const Vec3& position, std::span<const double> yaws,
                            const ViewGainOptions& options, Scratch& scratch) const {
  VoxelCache& cache = voxelCache();
  if (cache.owner != id_ || cache.revision != map_.revision() || cache.keys.size() > (1u << 22)) {
    cache.owner = id_;
    cache.revision = map_.revision();
    cache.index.clear();
    cache.keys.clear();
    cache.states.clear();
    cache.values.clear();
  }
  scratch.seen.clear();
  scratch.reached.clear();
  scratch.reached_centres.clear();
  scratch.state.clear();
  scratch.voxels.clear();
  scratch.centres.clear();

  std::bitset<kAzimuthBins> needed;
  double length = 0.0;
  for (const CameraInfo& camera : cameras_) {
    const double range = rangeFor(camera, options);
    if (!(range > 0.0)) continue;
    length = std::max(length, range + camera.camera.body_T_camera.translation().norm());
    for (double yaw : yaws) {
      const int shift = azimuthBin(yaw);
      needed |= (camera.azimuths << shift) | (camera.azimuths >> (kAzimuthBins - shift));
    }
  }
  if (!(length > 0.0) || needed.none()) return;

  const KeyCoder& coder = map_.coder();
  const Vec3 grow = Vec3::Constant(0.5 * coder.resolution());
  const Vec3 lo = workspace_.min - grow;
  const Vec3 hi = workspace_.max + grow;
  const double near2 = std::pow(kNearFraction * coder.resolution(), 2);
  for (std::size_t r = 0; r < rows_.size(); ++r) {
    const Row& row = rows_[r];
    // Columns of neighbouring rows are staggered so rays do not line up along meridians.
    const double offset = (r % 2 == 0) ? 0.25 : 0.75;
    for (int c = 0; c < row.columns; ++c) {
      const double az = kTwoPi * (c + offset) / row.columns;
      if (!needed.test(std::size_t(azimuthBin(az)))) continue;
      const Vec3 d(row.cos_e * std::cos(az), row.cos_e * std::sin(az), row.sin_e);
      double t0, t1;
      if (!walk::clipToBox(position, d, lo, hi, t0, t1) || t1 < 0.0) continue;
      walk::ray(coder, position, d, std::min(length, t1), [&](const VoxelKey& key) {
        const std::uint64_t packed = key.packed();
        std::uint32_t* seen = scratch.seen.find(packed);
        std::uint32_t local;
        if (seen) {
          local = *seen;
        } else {
          std::uint32_t at;
          if (std::uint32_t* cached = cache.index.find(packed)) {
            at = *cached;
          } else {
            at = std::uint32_t(cache.keys.size());
            cache.index.insert(packed, at);
            cache.keys.push_back(key);
            cache.states.push_back(map_.state(key));
            cache.values.push_back(std::numeric_limits<float>::quiet_NaN());
          }
          local = std::uint32_t(scratch.reached.size());
          scratch.seen.insert(packed, local);
          const Vec3 centre = coder.centre(key);
          scratch.reached.push_back(at);
          scratch.reached_centres.push_back(centre);
          scratch.state.push_back(workspace_.contains(centre) ? kInWorkspace : 0);
        }
        // A voxel counts once some ray passes close to its centre: rays that only graze a corner
        // at an occlusion edge would otherwise count voxels whose centre is hidden, which the
        // reference (a line to the centre) does not.
        std::uint8_t& flags = scratch.state[local];
        if ((flags & (kInWorkspace | kNearCentre)) == kInWorkspace) {
          const Vec3 w = scratch.reached_centres[local] - position;
          const double along = w.dot(d);
          if ((w - along * d).squaredNorm() <= near2) flags |= kNearCentre;
        }
        return cache.states[scratch.reached[local]].occupancy != Occupancy::kOccupied;
      });
    }
  }
  for (std::size_t i = 0; i < scratch.reached.size(); ++i)
    if (scratch.state[i] == (kInWorkspace | kNearCentre)) {
      scratch.voxels.push_back(scratch.reached[i]);
      scratch.centres.push_back(scratch.reached_centres[i]);
    }
}

void PanoramaViewGain::valueVoxels(Scratch& scratch) const {
  VoxelCache& cache = voxelCache();
  scratch.pending.clear();
  for (std::uint32_t v : scratch.voxels)
    if (std::isnan(cache.values[v])) scratch.pending.push_back(v);
  if (scratch.pending.empty()) return;
  scratch.inputs.clear();
  for (std::uint32_t v : scratch.pending)
    scratch.inputs.add(map_, gain_, cache.keys[v], cache.states[v]);
  scratch.inputs.evaluate(map_, gain_, scratch.values);
  for (std::size_t i = 0; i < scratch.pending.size(); ++i)
    cache.values[scratch.pending[i]] = scratch.values[i];
}

void PanoramaViewGain::evaluate(const Vec3& position, std::span<const double> yaws,
                                std::span<double> gains, const ViewGainOptions& options) const {
  if (yaws.size() != gains.size())
    throw std::invalid_argument("PanoramaViewGain::evaluate: " + std::to_string(yaws.size()) +
                                " yaws but " + std::to_string(gains.size()) + " gain slots");
  thread_local Scratch scratch;
  cast(position, yaws, options, scratch);
  valueVoxels(scratch);
  const VoxelCache& cache = voxelCache();
  std::vector<walk::Frustum> frusta;
  for (std::size_t y = 0; y < yaws.size(); ++y) {
    frusta.clear();
    const Transform world_T_body = Pose{position, yaws[y]}.transform();
    for (const CameraInfo& camera : cameras_)
      frusta.emplace_back(world_T_body * camera.camera.body_T_camera, camera.camera.intrinsics,
                          rangeFor(camera, options));
    double sum = 0.0;
    for (std::size_t i = 0; i < scratch.voxels.size(); ++i)
      for (const walk::Frustum& f : frusta)
        if (f.contains(scratch.centres[i])) {
          sum += cache.values[scratch.voxels[i]];
          break;
        }
    gains[y] = sum;
  }
}

void PanoramaViewGain::visibleVoxels(const Vec3& position, double yaw,
                                     const ViewGainOptions& options,
                                     std::vector<VoxelKey>& out) const {
  Scratch scratch;
  const double yaws[1] = {yaw};
  cast(position, yaws, options, scratch);
  const VoxelCache& cache = voxelCache();
  std::vector<walk::Frustum> frusta;
  const Transform world_T_body = Pose{position, yaw}.transform();
  for (const CameraInfo& camera : cameras_)
    frusta.emplace_back(world_T_body * camera.camera.body_T_camera, camera.camera.intrinsics,
                        rangeFor(camera, options));
  out.clear();
  for (std::size_t i = 0; i < scratch.voxels.size(); ++i)
    for (const walk::Frustum& f : frusta)
      if (f.contains(scratch.centres[i])) {
        out.push_back(cache.keys[scratch.voxels[i]]);
        break;
      }
  std::sort(out.begin(), out.end(),
            [](const VoxelKey& a, const VoxelKey& b) { return a.packed() < b.packed(); });
}

}  // namespace nbv
