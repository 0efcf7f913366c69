// sensor `pinhole_rgbd` — a pinhole RGB-D camera (ZED-like) with the paper's axial depth noise and
// OctoMap's inverse sensor model.
//
// Forward model (sec. 3 of the paper): the measured z-depth is z + N(0, sigma^2) with
// sigma = lambda * z^2 (axial noise, lambda_a = 0.005). Scaling z moves the point along its pixel
// ray, so the noise is along the ray. Returns at or below the camera's min_range or at or beyond
// its max_range (z-depth, metres) after noise are dropped (set to 0).
//
// Inverse model `hornung` (Hornung et al. 2013, OctoMap's defaults): the endpoint voxel gets
// logodds(hit), every voxel the ray crosses before it logodds(miss), and log-odds are clamped to
// [logodds(clamp_min), logodds(clamp_max)] (eq. 3). The paper's `axial_gaussian` model (eqs. 6-7)
// is not implemented yet.
//
// Parameters:
//   noise          axial    none | axial
//   lambda         0.005    axial noise coefficient, sigma = lambda * z^2 (1/m)
//   inverse_model  hornung  hornung
//   hit            0.7      P(occupied | endpoint)
//   miss           0.4      P(occupied | ray passed through)
//   clamp_min      0.1192   lower clamping probability
//   clamp_max      0.971    upper clamping probability
#include <nbv/sensor_model.h>

#include <cmath>
#include <stdexcept>
#include <string>

namespace nbv {
namespace {

float logOddsOf(double p) { return float(std::log(p / (1.0 - p))); }

class PinholeRgbd : public SensorModel {
 public:
  void configure(const Params& params, const Services&) override {
    const std::string noise = params.get("noise", "axial", "forward depth noise: none | axial");
    lambda_ = params.get("lambda", 0.005, "axial noise: sigma = lambda * z^2, per metre");
    const std::string model =
        params.get("inverse_model", "hornung", "inverse sensor model: hornung");
    const double hit = params.get("hit", 0.7, "P(occupied) given to a ray's endpoint voxel");
    const double miss = params.get("miss", 0.4, "P(occupied) given to voxels a ray passes through");
    const double clamp_min = params.get("clamp_min", 0.1192, "lower clamping probability");
    const double clamp_max = params.get("clamp_max", 0.971, "upper clamping probability");

    if (noise == "none")
      axial_ = false;
    else if (noise == "axial")
      axial_ = true;
    else
      fail(params, "noise", "'" + noise + "' is not a noise model; options: none, axial");
    if (!(lambda_ >= 0.0) || !std::isfinite(lambda_))
      fail(params, "lambda", "must be a finite number >= 0, got " + std::to_string(lambda_));
    if (model != "hornung")
      fail(params, "inverse_model",
           "'" + model + "' is not an inverse model of this sensor; options: hornung");
    if (!(hit > 0.5 && hit < 1.0))
      fail(params, "hit", "must be in (0.5, 1), got " + std::to_string(hit));
    if (!(miss > 0.0 && miss < 0.5))
      fail(params, "miss", "must be in (0, 0.5), got " + std::to_string(miss));
    if (!(clamp_min > 0.0 && clamp_min < 0.5))
      fail(params, "clamp_min", "must be in (0, 0.5), got " + std::to_string(clamp_min));
    if (!(clamp_max > 0.5 && clamp_max < 1.0))
      fail(params, "clamp_max", "must be in (0.5, 1), got " + std::to_string(clamp_max));

    hit_log_odds_ = logOddsOf(hit);
    model_.name = model;
    model_.miss_log_odds = logOddsOf(miss);
    model_.clamp_min_log_odds = logOddsOf(clamp_min);
    model_.clamp_max_log_odds = logOddsOf(clamp_max);
  }

  void applyNoise(const Camera& camera, ImageView<float> depth, Rng& rng) const override {
    // Compared in the image's precision, so a depth written as 0.2 is "at" a 0.2 m limit.
    const float min_range = float(camera.intrinsics.min_range);
    const float max_range = float(camera.intrinsics.max_range);
    // Row-major, one normal draw per valid return: the stream, hence the result, depends only
    // on the image and the seed.
    for (int y = 0; y < depth.height; ++y) {
      for (int x = 0; x < depth.width; ++x) {
        float& d = depth.at(x, y);
        if (!(d > 0.0f) || !std::isfinite(d)) {
          d = 0.0f;
          continue;
        }
        double z = d;
        if (axial_) z += lambda_ * z * z * rng.normal();
        const float measured = float(z);
        d = (measured <= min_range || measured >= max_range) ? 0.0f : measured;
      }
    }
  }

  InverseModel inverseModel() const override { return model_; }

  void hitLogOdds(std::span<const float> ranges, std::span<float> log_odds) const override {
    if (ranges.size() != log_odds.size())
      throw std::invalid_argument("hitLogOdds: " + std::to_string(ranges.size()) +
                                  " ranges but room for " + std::to_string(log_odds.size()));
    for (float& l : log_odds) l = hit_log_odds_;
  }

 private:
  [[noreturn]] static void fail(const Params& params, const std::string& key,
                                const std::string& what) {
    throw ParamError(params.where(key) + ": " + params.context() + ": key '" + key + "': " + what);
  }

  bool axial_ = true;
  double lambda_ = 0.005;
  float hit_log_odds_ = 0.0f;
  InverseModel model_;
};

}  // namespace
}  // namespace nbv

NBV_SENSOR_MODEL_PLUGIN(nbv::PinholeRgbd, "pinhole_rgbd", "1.0.0",
                        "pinhole RGB-D camera: axial depth noise, OctoMap (Hornung) inverse model")
