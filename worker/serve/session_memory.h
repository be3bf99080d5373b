// What a warm session's ranks use of their nodes' memory, for the
// scheduler's memory budget per node (scheduler/sessions/session_budget.h):
// the ranks on one node together, at their peak since the last reset.
//
// The ranks of a node map the same shared pages: the libraries' text (about
// 63 MiB resident in each rank here) and MPI's shared segments. A rank's
// resident set counts them, so the sum of the ranks' resident sets counted
// them once per rank (a 3-rank session of a 24^3 volume: 224 MiB, of which
// 36 MiB its ranks' own). Here each rank's own pages count (its peak
// resident set, VmHWM, less the shared pages resident now: a task's buffers
// count, not only the steps it keeps), and the shared pages once per node
// (the most of them any rank there has resident). Unlike the proportional
// set (PSS), this does not depend on what other processes on the node map.
#pragma once

#include <mpi.h>

#include <cstdint>

namespace worker {

// Forgets this process's peak resident set (Linux: /proc/self/clear_refs 5),
// so the next peak is the next task's.
void resetPeakMemory();

// This process's pages at their peak since the reset, split as above.
struct PeakMemory {
  uint64_t own = 0;     // its own (anonymous, private): VmHWM less `shared`
  uint64_t shared = 0;  // file-backed and shmem pages resident now (RssFile + RssShmem)
};
PeakMemory peakMemory();

// Collective over `comm`. The largest, over the nodes, of the ranks' own
// peaks summed plus the most shared pages of a rank there; the same on every rank.
uint64_t nodePeakMemoryBytes(MPI_Comm comm);

}  // namespace worker
