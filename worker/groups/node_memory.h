// The memory of a node and the share of each rank on it: what a rank may hold
// when the job does not say (--memory-per-rank). A node's memory is its
// MemAvailable, or less where the ranks run in a memory cgroup with a limit
// (a Slurm job's, a container's, a simulated node's), shared by the ranks of
// the job on that node. The budget of a group is the least over its ranks, and
// the node that sets it is named in what the farm says about memory.
#pragma once

#include <mpi.h>

#include <cstdint>
#include <string>

namespace worker {

// MemAvailable from /proc/meminfo in bytes (0 if unreadable).
uint64_t memAvailableBytes();
// What this process's memory cgroup has left below its limit (v1 or v2);
// 0 when there is no limit (or no cgroup file to read).
uint64_t cgroupRoomBytes();
// What a process here may still claim: MemAvailable, or the cgroup's room where that is less.
uint64_t nodeMemoryBytes();

struct MemoryBudget {
  uint64_t perRank = 0;      // the least share of any rank of the communicator
  std::string node;          // the node of that rank (its hostname)
  int ranksOnNode = 1;       // ranks sharing that node's memory
  uint64_t nodeBytes = 0;    // that node's memory
  bool cgroupLimit = false;  // that memory is its cgroup's room, not its MemAvailable
  // "node2: 1 GiB of room in its memory cgroup for its 2 ranks"
  std::string text() const;
};

// Collective over `comm`. The ranks on a node are those of `comm` there
// (MPI_COMM_TYPE_SHARED) or, where the MPI launcher says
// (OMPI_COMM_WORLD_LOCAL_SIZE, MPI_LOCALNRANKS), the whole job's there,
// whichever is more: so a render group's communicator gives the same answer
// as the world's. The same on every rank.
MemoryBudget measureMemoryBudget(MPI_Comm comm);
inline uint64_t defaultMemoryBudgetPerRank(MPI_Comm comm) { return measureMemoryBudget(comm).perRank; }

// 1.5 GiB, 512 MiB, 96 KiB.
std::string bytesText(uint64_t bytes);

}  // namespace worker
