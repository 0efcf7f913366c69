// sdk_example_gain: an out-of-tree gain used by the SDK test. Values each never-observed voxel at
// `weight` and every other voxel at zero: Bircher's eq. 13 with a scale, written against the
// installed SDK headers only.
// Parameters: weight (float, default 1).
#include <nbv/gain_function.h>

namespace {

class ExampleGain final : public nbv::GainFunction {
 public:
  void configure(const nbv::Params& params, const nbv::Services&) override {
    weight_ = params.get("weight", 1.0, "value of one never-observed voxel");
    if (!(weight_ > 0.0)) throw nbv::ParamError(params.where("weight") + ": weight must be > 0");
  }
  bool needsClassProbabilities() const override { return false; }
  void evaluate(const nbv::VoxelBatch& voxels, std::span<float> gains) const override {
    for (std::size_t i = 0; i < voxels.size; ++i)
      gains[i] = voxels.observed[i] ? 0.0f : float(weight_);
  }

 private:
  double weight_ = 1.0;
};

}  // namespace

NBV_GAIN_PLUGIN(ExampleGain, "sdk_example_gain", "1.0.0",
                "out-of-tree example: weight per never-observed voxel")
