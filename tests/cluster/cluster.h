// The simulated cluster a CTest fixture brought up (tests/cluster/CMakeLists.txt,
// deploy/slurm/local-cluster.sh up --nodes 3), for the tests that run the
// farm's programs on it: its commands, mpirun's options for it, and a scratch
// folder every node sees (the nodes' /tmp is their own).
#pragma once

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdlib>
#include <sstream>
#include <string>
#include <vector>

#include "farm/image/image.h"
#include "tests/scheduler/farm_harness.h"

namespace farmtest {

class Cluster {
 public:
  // "" when the cluster is up; else why not (the fixture's note: not root, no namespaces).
  static std::string whyNot() {
    const char* dir = getenv("VOLFARM_SLURM_DIR");
    if (!dir) return "run under CTest, whose fixture brings the simulated cluster up (VOLFARM_SLURM_DIR)";
    const fs::path skip = std::string(dir) + ".skip";
    if (fs::exists(skip)) return "no simulated cluster here: " + readFile(skip);
    return "";
  }

  Cluster() : dir(getenv("VOLFARM_SLURM_DIR")), script(std::string(VOLFARM_SOURCE_DIR) + "/deploy/slurm/local-cluster.sh") {
    // Test folders (farmtest::Farm, scratch_dir.h) must be on storage every node sees.
    const fs::path shared = dir / "scratch";  // inside the state folder: every node sees it, down removes it
    fs::create_directories(shared);
    setenv("TMPDIR", shared.c_str(), 1);
    setenv("SLURM_CONF", (dir / "slurm.conf").c_str(), 1);
    // The nodes share this machine's cores (as mpirun-args says for mpirun).
    setenv("OMPI_MCA_mpi_yield_when_idle", "1", 1);
  }

  Outcome command(const std::vector<std::string>& args, double timeout = 120) const {
    std::vector<std::string> argv = {"bash", script};
    argv.insert(argv.end(), args.begin(), args.end());
    return run(argv, timeout);
  }
  // The command's first line of output; a failed command fails the test.
  std::string line(const std::vector<std::string>& args) const {
    const Outcome r = command(args);
    EXPECT_EQ(r.exitCode, 0) << r.err;
    return r.out.substr(0, r.out.find('\n'));
  }
  std::vector<std::string> mpirunArgs() const {
    std::istringstream words(line({"mpirun-args", "--no-host"}));
    std::vector<std::string> args;
    for (std::string w; words >> w;) args.push_back(w);
    return args;
  }
  // mpirun on `hosts` (node1:2,node2:2), one rank per slot, then `argv`.
  std::vector<std::string> mpirun(const std::string& hosts, const std::vector<std::string>& argv) const {
    int ranks = 0;
    std::istringstream slots(hosts);
    for (std::string s; std::getline(slots, s, ',');) ranks += std::stoi(s.substr(s.find(':') + 1));
    std::vector<std::string> cmd = {MPIEXEC};
    for (const std::string& a : mpirunArgs()) cmd.push_back(a);
    cmd.insert(cmd.end(), {"--host", hosts, "-np", std::to_string(ranks)});
    cmd.insert(cmd.end(), argv.begin(), argv.end());
    return cmd;
  }
  std::string headAddress() const { return line({"head-address"}); }
  void fail(const std::string& node) const { EXPECT_EQ(command({"fail-node", node}).exitCode, 0); }
  void cut(const std::string& node) const { EXPECT_EQ(command({"cut-node", node}).exitCode, 0); }
  void heal(const std::string& node) const { EXPECT_EQ(command({"heal-node", node}).exitCode, 0); }

  fs::path dir;
  std::string script;
};

// The largest difference of two 8-bit images in any channel (P ranks against one: at most 1).
inline int maxChannelDifference(const farm::ImageRGB8& a, const farm::ImageRGB8& b) {
  EXPECT_EQ(a.rgb.size(), b.rgb.size());
  int worst = 0;
  for (size_t i = 0; i < std::min(a.rgb.size(), b.rgb.size()); ++i) worst = std::max(worst, std::abs(a.rgb[i] - b.rgb[i]));
  return worst;
}

#define REQUIRE_CLUSTER()                                                               \
  if (const std::string why = ::farmtest::Cluster::whyNot(); !why.empty()) GTEST_SKIP() << why; \
  const ::farmtest::Cluster cluster

}  // namespace farmtest
