// nbv-bench plugin SDK: gain functions.
// The information a voxel is worth to a viewpoint that would see it, evaluated in batches.
#pragma once

#include <span>

#include "abi.h"
#include "params.h"
#include "services.h"
#include "types.h"

namespace nbv {

inline constexpr std::uint32_t kGainFunctionApi = 1;

class NBV_SDK_API GainFunction {
 public:
  virtual ~GainFunction() = default;
  virtual void configure(const Params& params, const Services& services) = 0;
  // True when evaluate() reads VoxelBatch::class_probs (the host only fills it then).
  virtual bool needsClassProbabilities() const = 0;
  // gains[i] = value of voxel i. Must be thread-safe (called concurrently after configure).
  virtual void evaluate(const VoxelBatch& voxels, std::span<float> gains) const = 0;
};

}  // namespace nbv

#define NBV_GAIN_PLUGIN(CLASS, NAME, VERSION, SUMMARY) \
  NBV_DEFINE_PLUGIN(kGainFunction, GainFunction, ::nbv::kGainFunctionApi, CLASS, NAME, VERSION, SUMMARY)
