// Tasks on this machine: `mpirun -np N --bind-to none farm-render ...` (the
// binding docs/benchmarks.md recommends: every rank may use every core, and
// --threads shares them out), each launch the leader of its own session.
#pragma once

#include <sys/types.h>

#include <map>
#include <memory>
#include <string>
#include <vector>

#include "scheduler/launcher.h"

namespace scheduler {

struct LocalLauncherOptions {
  std::string mpirun = "mpirun";
  std::vector<std::string> mpirunArgs = {"--bind-to", "none"};
};

// mpirun's rsh agent among its options (--mca plm_rsh_agent X), "" when not given.
std::string rshAgentOf(const std::vector<std::string>& mpirunArgs);

class LocalLauncher : public Launcher {
 public:
  explicit LocalLauncher(LocalLauncherOptions options = {});
  const char* name() const override { return "local"; }
  std::string launch(const LaunchSpec& spec) override;
  std::map<std::string, LaunchPoll> poll(const std::vector<std::string>& ids) override;
  void stop(const std::string& id) override;
  void kill(const std::string& id) override;
  bool owns(const std::string& id) const override { return id.rfind("local:", 0) == 0; }
  // The nodes mpirun said it lost ("Remote daemon: ... on node NAME"), and
  // those its rsh agent cannot reach now (where the options name an agent).
  std::vector<LostNode> lostNodes(const std::string& id, const std::vector<std::string>& nodes,
                                  const std::string& log) override;

  // The mpirun (or program) command line for a spec, for logs and tests.
  std::vector<std::string> commandLine(const LaunchSpec& spec) const;

 private:
  LaunchPoll pollOne(const std::string& id);
  LocalLauncherOptions options_;
  std::map<pid_t, int> exited_;  // our children that ended: exit code (128 + signal)
};

}  // namespace scheduler
