// Runs the built farm-render as a user would (tests of the command line):
// the exit code and everything it printed, and a scratch folder per suite.
#pragma once

#include <sys/wait.h>

#include <cstdio>
#include <filesystem>
#include <string>

#include "scratch_dir.h"

namespace farmtest {

struct CliRun {
  int exitCode;
  std::string output;  // stdout and stderr
};

inline CliRun runFarmRender(const std::string& args) {
  const std::string cmd = std::string(VOLFARM_BINARY_DIR) + "/worker/farm-render " + args + " 2>&1";
  FILE* p = popen(cmd.c_str(), "r");
  std::string out;
  char buf[4096];
  while (p && fgets(buf, sizeof buf, p)) out += buf;
  const int status = p ? pclose(p) : -1;
  return {WIFEXITED(status) ? WEXITSTATUS(status) : 128, out};
}

// `name` in the folder `folder` of this test process's scratch folder.
inline std::filesystem::path scratchFile(const std::string& folder, const std::string& name) {
  return scratchFolder(folder) / name;
}

}  // namespace farmtest
