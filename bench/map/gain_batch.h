// One GainFunction::evaluate call over voxel arrays, as every view-gain evaluator makes it.
#pragma once

#include <nbv/gain_function.h>

#include <cstdint>
#include <span>
#include <vector>

namespace nbv {

// values[i] = gain of voxel i. `class_probs` is n × num_classes row-major, or null when the gain
// does not read semantics. `values` is resized to n.
inline void evaluateGain(const GainFunction& gain, std::span<const float> p_occupied,
                         std::span<const std::uint8_t> observed, const float* class_probs,
                         int num_classes, double resolution, std::vector<float>& values) {
  VoxelBatch batch;
  batch.size = p_occupied.size();
  batch.p_occupied = p_occupied.data();
  batch.observed = observed.data();
  batch.class_probs = class_probs;
  batch.num_classes = num_classes;
  batch.voxel_volume = resolution * resolution * resolution;
  values.assign(batch.size, 0.0f);
  if (batch.size > 0) gain.evaluate(batch, values);
}

}  // namespace nbv
