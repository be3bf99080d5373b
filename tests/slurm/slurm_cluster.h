// What the tests on the local Slurm cluster share: whether it is up (the
// CTest fixture's note says why not), sbatch's job id, waiting for a job to
// leave the queue.
#pragma once

#include <gtest/gtest.h>

#include <cstdlib>
#include <string>

#include "tests/scheduler/farm_harness.h"

namespace farmtest {

// Why the cluster cannot be here (the fixture's note beside its folder, the
// one SLURM_CONF is in: not root, no Slurm), or "".
inline std::string whyNoSlurm() {
  const char* conf = getenv("SLURM_CONF");
  if (!conf) return "run under CTest, which brings the local cluster up (SLURM_CONF)";
  const fs::path skip = fs::path(conf).parent_path().string() + ".skip";
  return fs::exists(skip) ? readFile(skip) : "";
}

#define REQUIRE_SLURM()                                                         \
  if (const std::string why = whyNoSlurm(); !why.empty()) GTEST_SKIP() << why; \
  ASSERT_EQ(run({"scontrol", "ping"}, 20).exitCode, 0) << "the local cluster is not up"

inline std::string sbatchId(const Outcome& r) {
  std::string id = r.out.substr(0, r.out.find_first_of(";\n"));
  return id;
}

// A field of Slurm's record of a job (scontrol -o show job: JobState, NodeList, ExcNodeList...), "" when absent.
inline std::string scontrolField(const std::string& job, const std::string& key) {
  const std::string out = run({"scontrol", "-o", "show", "job", job}, 20).out;
  const size_t at = out.find(" " + key + "=");
  if (at == std::string::npos) return "";
  const size_t from = at + key.size() + 2;
  return out.substr(from, out.find_first_of(" \n", from) - from);
}

// Polls squeue until the job has left it (sbatch --wait polls slowly).
inline bool waitForSlurmJob(const std::string& id, double seconds) {
  return eventually([&] { return run({"squeue", "-h", "-j", id}, 20).out.find(id) == std::string::npos; }, seconds);
}

}  // namespace farmtest
