// Tasks through Slurm: each launch is a batch job (sbatch --parsable) of N
// tasks that runs `srun --mpi=pmix farm-render ...` (shared/STACK.md: pmix is
// the MPI plug-in that works with Debian's OpenMPI); squeue says whether it
// waits or runs, scontrol how it ended; stop is scancel. The scheduler polls
// squeue (sbatch --wait polls slowly).
#pragma once

#include <functional>
#include <map>
#include <string>
#include <vector>

#include "scheduler/launcher.h"

namespace scheduler {

struct SlurmLauncherOptions {
  std::string sbatch = "sbatch", squeue = "squeue", scancel = "scancel", scontrol = "scontrol", sinfo = "sinfo";
  std::vector<std::string> srun = {"srun", "--mpi=pmix"};
  std::vector<std::string> sbatchArgs;  // e.g. --partition=render
};

class SlurmLauncher : public Launcher {
 public:
  explicit SlurmLauncher(SlurmLauncherOptions options = {});
  const char* name() const override { return "slurm"; }
  std::string launch(const LaunchSpec& spec) override;
  std::map<std::string, LaunchPoll> poll(const std::vector<std::string>& ids) override;
  void stop(const std::string& id) override;
  void kill(const std::string& id) override;
  bool owns(const std::string& id) const override { return id.rfind("slurm:", 0) == 0; }
  double pollSeconds() const override { return 1; }
  // The nodes of the job that Slurm has set down or finds not responding.
  std::vector<LostNode> lostNodes(const std::string& id, const std::vector<std::string>& nodes,
                                  const std::string& log) override;
  // The job's nodes (its NodeList, expanded).
  std::vector<std::string> nodesOf(const std::string& id) override;
  // Its ranks on each of its nodes, from the allocation's CPUs there
  // (`scontrol -d show job`, ranksPerNodeOf).
  std::map<std::string, int> ranksPerNode(const std::string& id) override;
  bool choosesNodes() const override { return true; }
  // squeue's jobs (any state it lists) whose name starts with `prefix`.
  std::vector<std::string> launchesNamed(const std::string& prefix) override;
  // CPUs of the nodes that take jobs (sinfo), leaving out `excluded`.
  int capacity(const std::vector<std::string>& excluded) override;
  std::map<std::string, int> nodeCpus(const std::vector<std::string>& excluded) override;

  // The batch script of a spec (what launch() submits).
  std::string batchScript(const LaunchSpec& spec) const;

 private:
  LaunchPoll finalState(const std::string& jobId);
  std::vector<std::string> hostnames(const std::string& list);  // a node list expanded (scontrol show hostnames)
  SlurmLauncherOptions options_;
};

// The ranks of a job on each node, from `scontrol -d -o show job`'s text: its
// NumTasks over the nodes in the order Slurm lists them, each node taking as
// many as its allocated CPUs hold (CPU_IDs over CPUs/Task), as srun's default
// block distribution places them. `hostnames` expands a node list
// ("node[1-2]": scontrol show hostnames). Empty when the text has no details.
std::map<std::string, int> ranksPerNodeOf(const std::string& detail,
                                          const std::function<std::vector<std::string>(const std::string&)>& hostnames);

// A word for a POSIX shell, single-quoted when it needs to be.
std::string shellQuote(const std::string& word);

}  // namespace scheduler
