#include "scheduler/host_pool.h"

#include <algorithm>
#include <sstream>
#include <stdexcept>

namespace scheduler {

std::vector<std::pair<std::string, int>> parseHosts(const std::string& list) {
  std::vector<std::pair<std::string, int>> hosts;
  std::istringstream items(list);
  for (std::string item; std::getline(items, item, ',');) {
    if (item.empty()) continue;
    const size_t colon = item.find(':');
    const std::string name = item.substr(0, colon);
    int slots = 1;
    if (colon != std::string::npos) {
      const std::string n = item.substr(colon + 1);
      if (n.empty() || n.find_first_not_of("0123456789") != std::string::npos || (slots = std::stoi(n)) < 1)
        throw std::invalid_argument("--hosts: '" + item + "' is not NAME or NAME:SLOTS with SLOTS >= 1");
    }
    if (name.empty()) throw std::invalid_argument("--hosts: an entry without a node name in '" + list + "'");
    for (const auto& [h, s] : hosts)
      if (h == name) throw std::invalid_argument("--hosts: " + name + " is listed twice");
    hosts.emplace_back(name, slots);
  }
  return hosts;
}

std::string hostsText(const std::vector<std::pair<std::string, int>>& hosts) {
  std::string s;
  for (const auto& [h, n] : hosts) s += (s.empty() ? "" : ",") + h + ":" + std::to_string(n);
  return s;
}

HostPool::HostPool(std::vector<std::pair<std::string, int>> hosts, double quarantineSeconds)
    : hosts_(std::move(hosts)), quarantine_(quarantineSeconds) {}

int HostPool::usedOn(const std::string& node) const {
  int used = 0;
  for (const auto& [task, slots] : held_)
    for (const auto& [h, n] : slots)
      if (h == node) used += n;
  return used;
}

bool HostPool::isLost(const std::string& node, double now) const {
  const auto l = lostAt_.find(node);
  return l != lostAt_.end() && now - l->second < quarantine_;
}

bool HostPool::knows(const std::string& node) const {
  return std::any_of(hosts_.begin(), hosts_.end(), [&](const auto& h) { return h.first == node; });
}

int HostPool::capacity(double now) const {
  int c = 0;
  for (const auto& [h, n] : hosts_)
    if (!isLost(h, now)) c += n;
  return c;
}

int HostPool::freeSlots(double now) const {
  int f = 0;
  for (const auto& [h, n] : hosts_)
    if (!isLost(h, now)) f += std::max(0, n - usedOn(h));
  return f;
}

std::optional<std::vector<std::pair<std::string, int>>> HostPool::take(const std::string& task, int ranks, double now) {
  std::vector<std::pair<std::string, int>> free;  // node, free slots, in --hosts order
  for (const auto& [h, n] : hosts_)
    if (!isLost(h, now) && n > usedOn(h)) free.emplace_back(h, n - usedOn(h));
  std::vector<std::pair<std::string, int>> slots;
  // One node that has them all, the one with the fewest to spare (best fit).
  const auto one = std::min_element(free.begin(), free.end(), [&](const auto& a, const auto& b) {
    const bool fitA = a.second >= ranks, fitB = b.second >= ranks;
    return fitA != fitB ? fitA : a.second < b.second;
  });
  if (one != free.end() && one->second >= ranks) {
    slots.emplace_back(one->first, ranks);
  } else {
    std::stable_sort(free.begin(), free.end(), [](const auto& a, const auto& b) { return a.second > b.second; });
    int left = ranks;
    for (const auto& [h, n] : free) {
      if (left == 0) break;
      slots.emplace_back(h, std::min(n, left));
      left -= std::min(n, left);
    }
    if (left > 0) return std::nullopt;
  }
  held_[task] = slots;
  return slots;
}

void HostPool::give(const std::string& task) { held_.erase(task); }

void HostPool::hold(const std::string& task, const std::vector<std::pair<std::string, int>>& slots) {
  held_[task] = slots;
}

void HostPool::markLost(const std::string& node, double now) { lostAt_[node] = now; }

std::vector<std::string> HostPool::lostNodes(double now) const {
  std::vector<std::string> lost;
  for (const auto& [h, t] : lostAt_)
    if (isLost(h, now)) lost.push_back(h);
  return lost;
}

}  // namespace scheduler
