// The base of the bench's view-gain evaluators: evaluateBatch spreads the viewpoints over TBB's
// worker threads, each on whichever thread takes it. A subclass's evaluate() must be thread-safe
// (scratch and caches per thread) and give the same numbers on any thread, so the gains do not
// depend on the thread count.
#pragma once

#include <nbv/services.h>

#include <span>

namespace nbv {

class ParallelViewGain : public ViewGain {
 public:
  void evaluateBatch(std::span<const ViewQuery> queries,
                     const ViewGainOptions& options) const override;
};

}  // namespace nbv
