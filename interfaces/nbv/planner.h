// nbv-bench plugin SDK: planners.
// A planner plans on the map (never the ground truth) through the services it was configured
// with, and returns the next path to fly or says why it will not.
#pragma once

#include <string>
#include <utility>
#include <vector>

#include "abi.h"
#include "params.h"
#include "services.h"
#include "types.h"

namespace nbv {

inline constexpr std::uint32_t kPlannerApi = 1;

struct PlanRequest {
  Pose current;
  int iteration = 0;
  double sim_time_s = 0.0;
};

enum class PlanStatus {
  kOk,             // path holds the poses to fly
  kNothingToGain,  // exploration is finished; the run ends with `reason`
  kNoPath,         // no safe move this time; the UAV hovers and the host asks again
};

struct PlanResult {
  PlanStatus status = PlanStatus::kNoPath;
  std::vector<Pose> path;  // poses to reach in order, after `current`
  double gain = 0.0;       // value of the chosen branch
  std::string reason;
  std::vector<std::pair<std::string, double>> stats;  // e.g. tree_size; become metrics columns
};

class NBV_SDK_API Planner {
 public:
  virtual ~Planner() = default;
  virtual void configure(const Params& params, const Services& services) = 0;
  virtual PlanResult plan(const PlanRequest& request) = 0;
};

}  // namespace nbv

#define NBV_PLANNER_PLUGIN(CLASS, NAME, VERSION, SUMMARY) \
  NBV_DEFINE_PLUGIN(kPlanner, Planner, ::nbv::kPlannerApi, CLASS, NAME, VERSION, SUMMARY)
