// Launchers start a task's processes and follow them: the local one through
// mpirun on this machine, the Slurm one through sbatch and squeue. A launch
// is named by an id that survives a restart of the scheduler ("local:PID:START",
// "slurm:JOBID"), so running tasks can be found again.
#pragma once

#include <map>
#include <string>
#include <utility>
#include <vector>

namespace scheduler {

struct LaunchSpec {
  std::string name;                    // e.g. "volfarm-12-3" (Slurm's job name)
  std::vector<std::string> argv;       // farm-render ... or farm-assemble ...
  int ranks = 1;
  std::string hosts;                   // local: mpirun's --host (node1:2,node2:2), "" for this machine
  std::vector<std::string> excludeNodes;  // Slurm: nodes it must not use (lost ones)
  bool mpi = true;                     // under mpirun / srun with `ranks` ranks
  int threadsPerRank = 0;              // 0: the program's own choice
  std::vector<std::pair<std::string, std::string>> env;
  std::string logPath;
  std::string workDir;
  double timeLimitSeconds = 0;         // Slurm: the allocation's --time (0: the partition's default)
};

enum class LaunchStatus {
  Pending,  // waiting for resources (Slurm's queue)
  Running,
  Exited,   // ended, exitCode known
  Gone,     // ended, exit code unknown (not our child, or Slurm forgot it)
};

struct LaunchPoll {
  LaunchStatus status = LaunchStatus::Gone;
  int exitCode = -1;
  std::string detail;  // e.g. Slurm's state
};

class Launcher {
 public:
  virtual ~Launcher() = default;
  virtual const char* name() const = 0;
  // Throws std::runtime_error when the launch is refused.
  virtual std::string launch(const LaunchSpec& spec) = 0;
  virtual std::map<std::string, LaunchPoll> poll(const std::vector<std::string>& ids) = 0;
  // Asks the launch to end (SIGTERM, scancel); kill() insists (SIGKILL to
  // every process). Neither waits: poll() says when it is gone.
  virtual void stop(const std::string& id) = 0;
  virtual void kill(const std::string& id) = 0;
  virtual bool owns(const std::string& id) const = 0;
  // Polls closer together than this are not made (Slurm's controller is asked
  // at most once a second).
  virtual double pollSeconds() const { return 0; }

  // Nodes: after a launch that ran on `nodes` ended in failure, the nodes it
  // lost (crashed or cut off), with why, as this launcher can tell; none
  // when it cannot tell or none was lost. `log` is the attempt's log.
  struct LostNode {
    std::string node, why;
  };
  virtual std::vector<LostNode> lostNodes(const std::string& id, const std::vector<std::string>& nodes,
                                          const std::string& log) {
    (void)id, (void)nodes, (void)log;
    return {};
  }
  // The nodes a launch runs on, where the launcher knows it (Slurm's record).
  virtual std::vector<std::string> nodesOf(const std::string& id) {
    (void)id;
    return {};
  }
  // The ranks a launch has on each node, where the launcher knows it (Slurm's
  // record of the allocation); empty when it does not, or before it runs.
  virtual std::map<std::string, int> ranksPerNode(const std::string& id) {
    (void)id;
    return {};
  }
  // True when the launcher, not the scheduler, places the ranks on nodes
  // (Slurm): a launch's nodes are known only once it runs (nodesOf).
  virtual bool choosesNodes() const { return false; }
  // The launches this launcher knows whose name starts with `prefix`, running
  // or waiting, by id: how a restarted scheduler finds what it started
  // without a record (Slurm knows its jobs by name). Empty where it cannot tell.
  virtual std::vector<std::string> launchesNamed(const std::string& prefix) {
    (void)prefix;
    return {};
  }
  // The CPUs of each node that takes jobs, leaving out `excluded`; empty when
  // unknown (or where the scheduler places the ranks itself).
  virtual std::map<std::string, int> nodeCpus(const std::vector<std::string>& excluded) {
    (void)excluded;
    return {};
  }
  // Ranks the nodes can take at once, leaving out `excluded`; -1 when unknown.
  virtual int capacity(const std::vector<std::string>& excluded) {
    (void)excluded;
    return -1;
  }
};

}  // namespace scheduler
