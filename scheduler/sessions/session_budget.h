// The memory budget per node of warm sessions: what a session is charged on
// each node it runs on, so that the sessions on a node never hold more than
// its budget (`farm-scheduler --session-memory`). A session is charged the
// most it was seen to use there (its ranks' own pages at their peak and the
// libraries once, which the session reports in its beats:
// worker/serve/session_memory.h) plus its
// launcher; before it has run a task, what sessions of its dataset used
// before, or else its ranks there times (--session-hold + what a rank uses
// at its start).
#pragma once

#include <cstdint>
#include <map>
#include <string>

namespace scheduler {

// "4G", "512M", "96K", "1000": bytes (K = 1024). Throws std::invalid_argument.
uint64_t sizeBytes(const std::string& text);
// This machine's memory: MemTotal (0 when unreadable).
uint64_t machineMemoryBytes();

// The ranks a session has on each node: `hosts` is "node1:2,node2:2" (the
// local launcher's --host list); "" is this machine ("localhost").
std::map<std::string, int> ranksOnNodes(const std::string& hosts, int ranks);

class SessionBudget {
 public:
  SessionBudget(uint64_t perNode, uint64_t holdPerRank) : perNode_(perNode), holdPerRank_(holdPerRank) {}
  uint64_t perNode() const { return perNode_; }  // 0: no budget

  // A session's charge on a node where it has `ranksOnNode` of its ranks,
  // given the most it reported using on one node (0: nothing yet).
  uint64_t charge(const std::string& key, int ranksOnNode, uint64_t reportedPeak) const;
  // A session's report: at its start (tasksDone 0) the cost of a rank, after
  // tasks what a session of its dataset uses.
  void learn(const std::string& key, int ranksOnNode, int tasksDone, uint64_t reportedPeak);

  // mpirun (or its daemon) beside a session's ranks on a node.
  static constexpr uint64_t kLauncherBytes = uint64_t(32) << 20;
  // What a rank costs at a session's start until a session has said: one
  // rank alone on its node, its libraries and its own base (memory_model.h's
  // kNodeLibraryBytes + kRankBaseBytes; measured 75 MiB).
  static constexpr uint64_t kRankStartBytes = uint64_t(80) << 20;

 private:
  uint64_t perNode_, holdPerRank_;
  uint64_t rankStartBytes_ = kRankStartBytes;
  std::map<std::string, uint64_t> usedByKey_;     // the most one node of a session of the key used
};

}  // namespace scheduler
