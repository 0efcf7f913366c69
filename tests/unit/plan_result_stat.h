// A planner statistic by name, for tests; a missing one is a test failure.
#pragma once

#include <gtest/gtest.h>
#include <nbv/planner.h>

#include <string>

namespace nbv::test {

inline double planStat(const PlanResult& r, const std::string& name) {
  for (const auto& [k, v] : r.stats)
    if (k == name) return v;
  ADD_FAILURE() << "no stat " << name;
  return -1.0;
}

}  // namespace nbv::test
