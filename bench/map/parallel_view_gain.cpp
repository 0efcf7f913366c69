#include "map/parallel_view_gain.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

namespace nbv {

void ParallelViewGain::evaluateBatch(std::span<const ViewQuery> queries,
                                     const ViewGainOptions& options) const {
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, queries.size(), 1),
                    [&](const tbb::blocked_range<std::size_t>& r) {
                      for (std::size_t i = r.begin(); i != r.end(); ++i)
                        evaluate(queries[i].position, queries[i].yaws, queries[i].gains, options);
                    });
}

}  // namespace nbv
