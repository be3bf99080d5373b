#include "worker/groups/node_memory.h"

#include <unistd.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <vector>

namespace worker {

namespace fs = std::filesystem;

namespace {

// A number from a cgroup file; 0 for "max", a missing file or no number.
uint64_t numberIn(const fs::path& file) {
  std::ifstream in(file);
  std::string word;
  if (!(in >> word) || word == "max") return 0;
  return std::strtoull(word.c_str(), nullptr, 10);
}

uint64_t statField(const fs::path& file, const std::string& key) {
  std::ifstream in(file);
  std::string k;
  uint64_t v = 0;
  while (in >> k >> v)
    if (k == key) return v;
  return 0;
}

// Limits above this are "no limit" (cgroup v1 writes the page-rounded int64 maximum).
constexpr uint64_t kNoLimit = uint64_t(1) << 60;

// The room below the limit of the cgroup folder `dir` (0: no limit there).
uint64_t roomIn(const fs::path& dir, bool v2) {
  const uint64_t limit = numberIn(dir / (v2 ? "memory.max" : "memory.limit_in_bytes"));
  if (limit == 0 || limit >= kNoLimit) return 0;
  const uint64_t used = numberIn(dir / (v2 ? "memory.current" : "memory.usage_in_bytes"));
  // Clean page cache is given back when needed: it is room.
  const uint64_t cache = statField(dir / "memory.stat", v2 ? "inactive_file" : "total_inactive_file");
  const uint64_t busy = used > cache ? used - cache : 0;
  return limit > busy ? limit - busy : 1;
}

}  // namespace

uint64_t memAvailableBytes() {
  std::ifstream in("/proc/meminfo");
  std::string key, unit;
  uint64_t value = 0;
  while (in >> key >> value >> unit)
    if (key == "MemAvailable:") return value * 1024;
  return 0;
}

uint64_t cgroupRoomBytes() {
  std::ifstream in("/proc/self/cgroup");
  uint64_t least = 0;
  for (std::string line; std::getline(in, line);) {
    // "4:memory:/path" (v1) or "0::/path" (v2)
    const size_t a = line.find(':'), b = line.find(':', a + 1);
    if (a == std::string::npos || b == std::string::npos) continue;
    const std::string controllers = line.substr(a + 1, b - a - 1), path = line.substr(b + 1);
    const bool v2 = controllers.empty();
    std::istringstream names(controllers);
    bool memory = v2;
    for (std::string c; std::getline(names, c, ',');) memory = memory || c == "memory";
    if (!memory) continue;
    std::vector<fs::path> roots = v2 ? std::vector<fs::path>{"/sys/fs/cgroup", "/sys/fs/cgroup/unified"}
                                     : std::vector<fs::path>{"/sys/fs/cgroup/memory"};
    for (const fs::path& root : roots) {
      std::error_code ec;
      if (!fs::exists(root / "cgroup.procs", ec)) continue;
      // A limit may be set on any level above this one: the least room counts.
      for (fs::path p = path; ; p = p.parent_path()) {
        const uint64_t room = roomIn(root / p.relative_path(), v2);
        if (room > 0) least = least == 0 ? room : std::min(least, room);
        if (p == p.parent_path() || p.empty()) break;
      }
    }
  }
  return least;
}

uint64_t nodeMemoryBytes() {
  const uint64_t available = memAvailableBytes(), room = cgroupRoomBytes();
  return room > 0 && (available == 0 || room < available) ? room : available;
}

std::string bytesText(uint64_t b) {
  std::ostringstream os;
  os.precision(3);
  if (b >= (uint64_t(1) << 30)) os << double(b) / double(uint64_t(1) << 30) << " GiB";
  else if (b >= (uint64_t(1) << 20)) os << double(b) / double(uint64_t(1) << 20) << " MiB";
  else os << double(b) / 1024.0 << " KiB";
  return os.str();
}

std::string MemoryBudget::text() const {
  return node + ": " + bytesText(nodeBytes) + (cgroupLimit ? " of room in its memory cgroup" : " MemAvailable") +
         " for its " + std::to_string(ranksOnNode) + " rank" + (ranksOnNode == 1 ? "" : "s");
}

MemoryBudget measureMemoryBudget(MPI_Comm comm) {
  MPI_Comm node;
  MPI_Comm_split_type(comm, MPI_COMM_TYPE_SHARED, 0, MPI_INFO_NULL, &node);
  int ranksOnNode = 1;
  MPI_Comm_size(node, &ranksOnNode);
  MPI_Comm_free(&node);
  for (const char* name : {"OMPI_COMM_WORLD_LOCAL_SIZE", "MPI_LOCALNRANKS"})
    if (const char* v = std::getenv(name)) ranksOnNode = std::max(ranksOnNode, std::atoi(v));
  ranksOnNode = std::max(ranksOnNode, 1);
  const uint64_t available = memAvailableBytes(), room = cgroupRoomBytes();
  const bool limited = room > 0 && (available == 0 || room < available);
  struct Mine {
    uint64_t perRank, nodeBytes;
    int ranks, limited;
    char host[64];
  } mine{};
  mine.nodeBytes = limited ? room : available;
  mine.perRank = mine.nodeBytes / uint64_t(ranksOnNode);
  mine.ranks = ranksOnNode;
  mine.limited = limited;
  gethostname(mine.host, sizeof mine.host - 1);
  // The smallest budget of all ranks, the same everywhere (ranks that chose
  // different group sizes would split the world inconsistently and hang),
  // and where it is.
  int size = 1;
  MPI_Comm_size(comm, &size);
  std::vector<Mine> all(static_cast<size_t>(size));
  MPI_Allgather(&mine, sizeof mine, MPI_BYTE, all.data(), sizeof mine, MPI_BYTE, comm);
  const Mine& least =
      *std::min_element(all.begin(), all.end(), [](const Mine& a, const Mine& b) { return a.perRank < b.perRank; });
  MemoryBudget b;
  b.perRank = least.perRank;
  b.node = least.host;
  b.ranksOnNode = least.ranks;
  b.nodeBytes = least.nodeBytes;
  b.cgroupLimit = least.limited != 0;
  return b;
}

}  // namespace worker
