// Clocks and best-time bookkeeping the benchmark programs share. On a shared machine wall time
// says how much of the cores a variant got; CPU time says how much work it is.
#pragma once

#include <time.h>

#include <algorithm>
#include <limits>
#include <map>
#include <string>

namespace nbv::bench_timing {

inline double cpuSeconds(clockid_t clock) {
  timespec t{};
  clock_gettime(clock, &t);
  return double(t.tv_sec) + 1e-9 * double(t.tv_nsec);
}
// This thread's CPU time.
inline double threadCpuSeconds() { return cpuSeconds(CLOCK_THREAD_CPUTIME_ID); }
// The process's CPU time, all threads.
inline double processCpuSeconds() { return cpuSeconds(CLOCK_PROCESS_CPUTIME_ID); }

// The fastest time seen per variant name.
class BestTimes {
 public:
  // True when `seconds` is the new best for `name` (or its first time).
  bool record(const std::string& name, double seconds) {
    auto [it, fresh] = best_.emplace(name, seconds);
    if (!fresh && seconds >= it->second) return false;
    it->second = seconds;
    return true;
  }
  // The best time, NaN when the variant never ran (e.g. filtered out).
  double get(const std::string& name) const {
    const auto it = best_.find(name);
    return it == best_.end() ? std::numeric_limits<double>::quiet_NaN() : it->second;
  }

 private:
  std::map<std::string, double> best_;
};

}  // namespace nbv::bench_timing
