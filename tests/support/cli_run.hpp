#pragma once
/// \file cli_run.hpp
/// Runs the `magmas` executable of the build (MAGMAS_CLI, set by the test's CMake)
/// for end-to-end tests of the verbs.
#include <array>
#include <cstdio>
#include <string>
#include <sys/wait.h>

namespace magmas::test {

struct CliRun {
  int code = -1;    ///< exit code (-1: did not exit normally)
  std::string out;  ///< stdout (and stderr when merged)
};

/// The shell command `cmd`: its exit code and stdout.
inline CliRun run_shell(const std::string& cmd) {
  CliRun r;
  FILE* p = popen(cmd.c_str(), "r");
  if (!p) return r;
  std::array<char, 4096> buf{};
  while (std::fgets(buf.data(), static_cast<int>(buf.size()), p)) r.out += buf.data();
  const int status = pclose(p);
  r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return r;
}

/// `magmas ARGS`; stderr merged into `out` or discarded.
inline CliRun run_cli(const std::string& args, bool merge_stderr = true) {
  return run_shell(std::string(MAGMAS_CLI) + " " + args + (merge_stderr ? " 2>&1" : " 2>/dev/null"));
}

/// The shipped paper configuration.
inline std::string paper_yaml() { return std::string(MAGMAS_SOURCE_DIR) + "/experiments/configs/paper.yaml"; }

}  // namespace magmas::test
