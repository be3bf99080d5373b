// The render-group size of a job: forced by the job or the command line
// (<compositing group-size="g"/>, --group-size), else the smallest group whose
// ranks can hold the volume's time steps (frame-parallel is the most
// efficient). What a rank holds is memory_model.h's; what it may hold is its
// node's memory over the ranks there (node_memory.h) or --memory-per-rank.
#pragma once

#include <mpi.h>

#include "farm/job/job_spec.h"
#include "farm/volume/volume_source.h"
#include "worker/groups/memory_model.h"
#include "worker/groups/node_memory.h"
#include "worker/groups/render_groups.h"

namespace worker {

// What one rank holds of the whole volume: the steps of a frame (memory_model.h).
uint64_t volumeHeldBytes(const farm::JobSpec& job, const farm::VolumeInfo& info, int timesteps);

// What a rank may hold: job.memoryPerRank (farm-render --memory-per-rank)
// when set, else its node's memory over its ranks, the least over `world`.
// Collective over `world`.
MemoryBudget memoryBudget(const farm::JobSpec& job, MPI_Comm world);
inline uint64_t memoryBudgetPerRank(const farm::JobSpec& job, MPI_Comm world) { return memoryBudget(job, world).perRank; }

// The choice resolveGroupSize makes, for `ranks` ranks with `budget` bytes each.
GroupSizeChoice groupSizeChoice(const farm::JobSpec& job, const farm::VolumeInfo& info, int timesteps, int ranks,
                                uint64_t budget);

// Collective over `world` (it measures the memory per rank on each node).
int resolveGroupSize(const farm::JobSpec& job, const farm::VolumeSource& source, MPI_Comm world);

}  // namespace worker
