#include "worker/serve/session_memory.h"

#include "worker/compositing/mpi_waiting.h"

#include <fstream>
#include <sstream>
#include <string>

namespace worker {

namespace {

// A "Vm...:  1234 kB" line of /proc/self/status in bytes (0 when absent).
uint64_t statusBytes(const std::string& field) {
  std::ifstream in("/proc/self/status");
  for (std::string line; std::getline(in, line);)
    if (line.rfind(field + ":", 0) == 0) {
      std::istringstream s(line.substr(field.size() + 1));
      uint64_t kb = 0;
      s >> kb;
      return kb << 10;
    }
  return 0;
}

}  // namespace

void resetPeakMemory() { std::ofstream("/proc/self/clear_refs") << "5"; }

uint64_t nodePeakMemoryBytes(MPI_Comm comm) {
  // After a task the other ranks wait here while rank 0 closes its file and
  // reports: asleep (mpi_waiting.h), then the collectives below find everyone.
  barrier(true, comm);
  MPI_Comm node;
  MPI_Comm_split_type(comm, MPI_COMM_TYPE_SHARED, 0, MPI_INFO_NULL, &node);
  const uint64_t hwm = statusBytes("VmHWM"), rss = statusBytes("VmRSS");
  unsigned long long mine = hwm > rss ? hwm : rss, onNode = 0, most = 0;
  MPI_Allreduce(&mine, &onNode, 1, MPI_UNSIGNED_LONG_LONG, MPI_SUM, node);
  MPI_Comm_free(&node);
  MPI_Allreduce(&onNode, &most, 1, MPI_UNSIGNED_LONG_LONG, MPI_MAX, comm);
  return most;
}

}  // namespace worker
