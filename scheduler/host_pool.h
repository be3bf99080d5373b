// The nodes the local launcher may start ranks on (farm-scheduler --hosts
// node1:2,node2:2): how many slots each has, which tasks hold which, and
// which nodes were lost. A task gets the slots it needs from the nodes that
// are up: one node if one has them all (its ranks then share memory), else
// the nodes with the most free slots first. A lost node takes no task until
// its quarantine ends (docs/scheduler.md, "A lost node costs one task").
#pragma once

#include <map>
#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace scheduler {

// "node1:2,node2:2" (a node without ":N" has one slot). Throws std::invalid_argument.
std::vector<std::pair<std::string, int>> parseHosts(const std::string& list);
// The other way: "node1:2,node2:2".
std::string hostsText(const std::vector<std::pair<std::string, int>>& hosts);

class HostPool {
 public:
  HostPool() = default;
  HostPool(std::vector<std::pair<std::string, int>> hosts, double quarantineSeconds);

  bool empty() const { return hosts_.empty(); }
  // Slots on the nodes that are up (lost ones in quarantine left out).
  int capacity(double now) const;
  int freeSlots(double now) const;
  // Slots for `ranks` ranks of task `task`, or none when they are not free now.
  std::optional<std::vector<std::pair<std::string, int>>> take(const std::string& task, int ranks, double now);
  void give(const std::string& task);
  // The slots a task holds (after a restart of the scheduler: what it was given).
  void hold(const std::string& task, const std::vector<std::pair<std::string, int>>& slots);

  void markLost(const std::string& node, double now);
  bool isLost(const std::string& node, double now) const;
  std::vector<std::string> lostNodes(double now) const;
  bool knows(const std::string& node) const;

 private:
  std::vector<std::pair<std::string, int>> hosts_;
  double quarantine_ = 0;
  std::map<std::string, std::vector<std::pair<std::string, int>>> held_;  // by task id
  std::map<std::string, double> lostAt_;
  int usedOn(const std::string& node) const;
};

}  // namespace scheduler
