// What a warm session's ranks use of their nodes' memory, for the
// scheduler's memory budget per node (scheduler/sessions/session_budget.h):
// the resident set of the ranks on one node, summed, at its peak since the
// last reset (VmHWM: a task's buffers count, not only the steps it keeps).
#pragma once

#include <mpi.h>

#include <cstdint>

namespace worker {

// Forgets this process's peak resident set (Linux: /proc/self/clear_refs 5),
// so the next peak is the next task's.
void resetPeakMemory();

// Collective over `comm`. The largest, over the nodes, of the summed peak
// resident set (VmHWM, or VmRSS where more) of the ranks on that node; the
// same on every rank.
uint64_t nodePeakMemoryBytes(MPI_Comm comm);

}  // namespace worker
