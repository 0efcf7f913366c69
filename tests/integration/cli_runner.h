// Running the nbv-bench binary from integration tests: the command's exit code and its combined
// stdout and stderr, and whole files as strings.
#pragma once

#include <sys/wait.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

namespace nbv::test {

struct CliResult {
  int code = 0;
  std::string output;  // stdout and stderr
};

// Runs `NBV_CLI args` through the shell.
inline CliResult runCli(const std::string& args) {
  const std::string cmd = std::string(NBV_CLI) + " " + args + " 2>&1";
  CliResult r;
  FILE* pipe = ::popen(cmd.c_str(), "r");
  if (!pipe) return {-1, "popen failed"};
  char buf[4096];
  while (std::fgets(buf, sizeof(buf), pipe)) r.output += buf;
  const int status = ::pclose(pipe);
  r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return r;
}

inline std::string slurp(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

}  // namespace nbv::test
