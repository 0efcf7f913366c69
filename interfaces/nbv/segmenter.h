// nbv-bench plugin SDK: segmenters.
// RGB (and depth; ground-truth labels for oracle and noise models) in, per-pixel class
// probabilities out, for the run's class list. The host checks the output (finite, sums to 1).
#pragma once

#include <cstdint>

#include "abi.h"
#include "params.h"
#include "services.h"
#include "types.h"

namespace nbv {

inline constexpr std::uint32_t kSegmenterApi = 1;

struct SegmenterInput {
  const Camera* camera = nullptr;
  ImageView<const std::uint8_t> rgb;     // 3 channels, R G B
  ImageView<const float> depth;          // z-depth metres, 0 = no return
  ImageView<const std::uint8_t> labels;  // ground-truth class ids; only for oracle-type models
};

class NBV_SDK_API Segmenter {
 public:
  virtual ~Segmenter() = default;
  virtual void configure(const Params& params, const Services& services) = 0;
  // Fills `out` (num_classes == the run's class count, same size as the input). An instance is
  // called from one thread at a time; the host makes one instance per worker thread.
  virtual void segment(const SegmenterInput& input, ProbabilityImage out) = 0;
  // True when segment() reads the ground-truth labels (the oracle and its noisy variants).
  virtual bool usesGroundTruth() const = 0;
};

}  // namespace nbv

#define NBV_SEGMENTER_PLUGIN(CLASS, NAME, VERSION, SUMMARY) \
  NBV_DEFINE_PLUGIN(kSegmenter, Segmenter, ::nbv::kSegmenterApi, CLASS, NAME, VERSION, SUMMARY)
