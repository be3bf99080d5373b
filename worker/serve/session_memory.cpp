#include "worker/serve/session_memory.h"

#include "worker/compositing/mpi_waiting.h"

#include <algorithm>
#include <fstream>
#include <map>
#include <sstream>
#include <string>

namespace worker {

namespace {

// The "Vm...:  1234 kB" lines of /proc/self/status, in bytes.
std::map<std::string, uint64_t> statusBytes() {
  std::map<std::string, uint64_t> out;
  std::ifstream in("/proc/self/status");
  for (std::string line; std::getline(in, line);) {
    const size_t colon = line.find(':');
    if (colon == std::string::npos || line.find(" kB") == std::string::npos) continue;
    std::istringstream s(line.substr(colon + 1));
    uint64_t kb = 0;
    if (s >> kb) out[line.substr(0, colon)] = kb << 10;
  }
  return out;
}

}  // namespace

void resetPeakMemory() { std::ofstream("/proc/self/clear_refs") << "5"; }

PeakMemory peakMemory() {
  auto status = statusBytes();
  const uint64_t peak = std::max(status["VmHWM"], status["VmRSS"]);
  const uint64_t shared = std::min(peak, status["RssFile"] + status["RssShmem"]);
  return {peak - shared, shared};
}

uint64_t nodePeakMemoryBytes(MPI_Comm comm) {
  // After a task the other ranks wait here while rank 0 closes its file and
  // reports: asleep (mpi_waiting.h), then the collectives below find everyone.
  barrier(true, comm);
  MPI_Comm node;
  MPI_Comm_split_type(comm, MPI_COMM_TYPE_SHARED, 0, MPI_INFO_NULL, &node);
  const PeakMemory mine = peakMemory();
  unsigned long long own = mine.own, shared = mine.shared, ownOnNode = 0, sharedOnNode = 0, most = 0;
  MPI_Allreduce(&own, &ownOnNode, 1, MPI_UNSIGNED_LONG_LONG, MPI_SUM, node);
  MPI_Allreduce(&shared, &sharedOnNode, 1, MPI_UNSIGNED_LONG_LONG, MPI_MAX, node);
  MPI_Comm_free(&node);
  unsigned long long onNode = ownOnNode + sharedOnNode;
  MPI_Allreduce(&onNode, &most, 1, MPI_UNSIGNED_LONG_LONG, MPI_MAX, comm);
  return most;
}

}  // namespace worker
