// What every benchmark program shares: the scene it measures on and its command line.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <vector>

namespace nbv::bench_args {

// NBV_BENCH_SCENE, else scenes/shipyard/scene.yaml, else scenes/ci_dock/scene.yaml, looked up
// from the current folder and up to two levels above it (build/ and build/bin/).
inline std::string scenePath() {
  if (const char* env = std::getenv("NBV_BENCH_SCENE")) return env;
  for (const char* rel : {"scenes/shipyard/scene.yaml", "scenes/ci_dock/scene.yaml"})
    for (const char* root : {".", "..", "../.."}) {
      const std::filesystem::path p = std::filesystem::path(root) / rel;
      if (std::filesystem::exists(p)) return p.string();
    }
  throw std::runtime_error(
      "no scene found: set NBV_BENCH_SCENE to a scene.yaml, or run from the repository root");
}

// argv without our own `--quick` flag (also NBV_BENCH_QUICK=1), ready for benchmark::Initialize.
struct Args {
  bool quick = false;
  std::vector<char*> argv;
  int argc() const { return int(argv.size()); }
};

// `quick_min_time`: a --benchmark_min_time=... flag appended in quick mode, or null.
inline Args parse(int argc, char** argv, const char* quick_min_time = nullptr) {
  Args a;
  const char* env = std::getenv("NBV_BENCH_QUICK");
  a.quick = env && std::string(env) == "1";
  for (int i = 0; i < argc; ++i) {
    if (std::strcmp(argv[i], "--quick") == 0)
      a.quick = true;
    else
      a.argv.push_back(argv[i]);
  }
  if (a.quick && quick_min_time) a.argv.push_back(const_cast<char*>(quick_min_time));
  return a;
}

// Where `flag` is in a.argv (end() when absent).
inline std::vector<char*>::iterator findFlag(Args& a, const char* flag) {
  return std::find_if(a.argv.begin(), a.argv.end(),
                      [&](const char* s) { return std::strcmp(s, flag) == 0; });
}

// Removes `flag` from a.argv; whether it was there.
inline bool takeFlag(Args& a, const char* flag) {
  const auto it = findFlag(a, flag);
  if (it == a.argv.end()) return false;
  a.argv.erase(it);
  return true;
}

// Removes `flag VALUE` from a.argv and returns VALUE as a positive number (a whole one when
// `whole`), or `fallback` when the flag is absent; throws std::invalid_argument naming the flag
// when VALUE is missing or not such a number.
inline double takePositive(Args& a, const char* flag, double fallback, bool whole = false) {
  const auto it = findFlag(a, flag);
  if (it == a.argv.end()) return fallback;
  char* end = nullptr;
  const double v = it + 1 != a.argv.end() ? std::strtod(*(it + 1), &end) : 0.0;
  if (!end || *end != '\0' || !(v > 0.0) || (whole && v != std::floor(v)))
    throw std::invalid_argument(std::string(flag) + " needs a positive " +
                                (whole ? "whole number" : "number"));
  a.argv.erase(it, it + 2);
  return v;
}

}  // namespace nbv::bench_args
