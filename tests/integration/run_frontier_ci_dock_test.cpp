// A whole CLI run on scenes/ci_dock with the frontier planner swapped in by --set alone: it
// completes, the referee sees no collision, the UAV moves and maps, the planner's statistics
// become metrics columns, and the same seed repeats the run exactly.
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "cli_runner.h"

namespace {

namespace fs = std::filesystem;

using Result = nbv::test::CliResult;
using nbv::test::runCli;

using nbv::test::slurp;

using nbv::test::scratch;
const std::string& kConfig = nbv::test::kCiDockConfig;

TEST(FrontierCiDockRun, ThirtyStepsAreSafeMoveMapAndRepeatExactly) {
  const fs::path a = scratch("frontier_ci_dock_a"), b = scratch("frontier_ci_dock_b");
  const std::string args =
      "-q run " + kConfig + " --steps 30 --seed 3 --set rig=M3 --set planner.type=frontier --out ";
  const Result ra = runCli(args + a.string());
  ASSERT_EQ(ra.code, 0) << ra.output;
  const auto manifest = nlohmann::json::parse(slurp(a / "manifest.json"));
  EXPECT_EQ(manifest["status"], "completed");
  EXPECT_EQ(manifest["plugins"]["planner"]["type"], "frontier");
  const auto summary = nlohmann::json::parse(slurp(a / "summary.json"));
  EXPECT_EQ(summary["collisions"].get<double>(), 0.0);
  EXPECT_GT(summary["path_length_m"].get<double>(), 3.0) << summary["stop_reason"];
  EXPECT_EQ(summary["steps"].get<int>(), 30) << summary["stop_reason"];

  const nbv::test::Csv metrics = nbv::test::readCsv(a / "metrics.csv");
  const std::vector<std::string>& header = metrics.header;
  std::size_t frontier_col = header.size(), occ_col = header.size();
  for (std::size_t i = 0; i < header.size(); ++i) {
    if (header[i] == "planner_frontier_voxels") frontier_col = i;
    if (header[i] == "occupied_cells") occ_col = i;
  }
  ASSERT_LT(frontier_col, header.size()) << "no planner_frontier_voxels column";
  ASSERT_LT(occ_col, header.size());
  const std::vector<std::vector<std::string>>& rows = metrics.rows;
  ASSERT_EQ(rows.size(), 30u);
  EXPECT_GT(std::stod(rows.front()[frontier_col]), 0.0);
  EXPECT_GT(std::stod(rows.back()[occ_col]), std::stod(rows.front()[occ_col]));

  const Result rb = runCli(args + b.string());
  ASSERT_EQ(rb.code, 0) << rb.output;
  EXPECT_EQ(slurp(a / "trajectory.csv"), slurp(b / "trajectory.csv"));
  EXPECT_EQ(slurp(a / "map.ply"), slurp(b / "map.ply"));
}

}  // namespace
