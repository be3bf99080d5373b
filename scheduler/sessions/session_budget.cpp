#include "scheduler/sessions/session_budget.h"

#include <algorithm>
#include <cstdlib>
#include <fstream>
#include <stdexcept>

namespace scheduler {

uint64_t sizeBytes(const std::string& text) {
  size_t used = 0;
  double value = 0;
  try {
    value = std::stod(text, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  std::string unit = text.substr(used);
  if (!unit.empty() && (unit.back() == 'B' || unit.back() == 'b')) unit.pop_back();
  static const std::map<std::string, int> shifts = {{"", 0},  {"K", 10}, {"k", 10}, {"M", 20}, {"m", 20},
                                                    {"G", 30}, {"g", 30}, {"T", 40}, {"t", 40}};
  const auto shift = shifts.find(unit);
  if (used == 0 || value < 0 || shift == shifts.end())
    throw std::invalid_argument("not a size: \"" + text + "\" (e.g. 4G, 512M, 96K)");
  return uint64_t(value * double(uint64_t(1) << shift->second));
}

uint64_t machineMemoryBytes() {
  std::ifstream in("/proc/meminfo");
  for (std::string line; std::getline(in, line);)
    if (line.rfind("MemTotal:", 0) == 0) return std::strtoull(line.c_str() + 9, nullptr, 10) << 10;
  return 0;
}

std::map<std::string, int> ranksOnNodes(const std::string& hosts, int ranks) {
  std::map<std::string, int> out;
  if (hosts.empty()) return {{"localhost", ranks}};
  size_t start = 0;
  while (start <= hosts.size()) {
    const size_t comma = std::min(hosts.find(',', start), hosts.size());
    const std::string item = hosts.substr(start, comma - start);
    const size_t colon = item.rfind(':');
    if (!item.empty()) out[item.substr(0, colon)] += colon == std::string::npos ? 1 : std::atoi(item.c_str() + colon + 1);
    start = comma + 1;
  }
  return out;
}

uint64_t SessionBudget::charge(const std::string& key, int ranksOnNode, uint64_t reportedPeak) const {
  const auto known = usedByKey_.find(key);
  const uint64_t expected = known != usedByKey_.end() ? known->second
                                                     : uint64_t(ranksOnNode) * (holdPerRank_ + rankStartBytes_);
  return std::max(expected, reportedPeak) + kLauncherBytes;
}

void SessionBudget::learn(const std::string& key, int ranksOnNode, int tasksDone, uint64_t reportedPeak) {
  if (reportedPeak == 0) return;  // an older farm-render that does not measure
  if (tasksDone == 0) {
    rankStartBytes_ = reportedPeak / uint64_t(std::max(1, ranksOnNode));
    return;
  }
  uint64_t& used = usedByKey_[key];
  used = std::max(used, reportedPeak);
}

}  // namespace scheduler
