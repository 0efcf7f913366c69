// ViewGain::evaluateBatch over TBB's worker threads, for the bench's evaluators: each viewpoint on
// whichever thread takes it. Their evaluate() is thread-safe (scratch and caches per thread) and
// gives the same numbers on any thread, so the gains do not depend on the thread count.
#pragma once

#include <nbv/services.h>

#include <span>

namespace nbv {

void evaluateInParallel(const ViewGain& view, std::span<const ViewQuery> queries,
                        const ViewGainOptions& options);

}  // namespace nbv
