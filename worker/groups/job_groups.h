// The render-group size of a job: forced by the job or the command line
// (<compositing group-size="g"/>, --group-size), else the smallest group whose
// ranks can hold one frame's volume data (frame-parallel is the most efficient).
#pragma once

#include <mpi.h>

#include "farm/job/job_spec.h"
#include "farm/volume/volume_source.h"
#include "worker/groups/render_groups.h"

namespace worker {

// Bytes of one frame's volume data: one time step, or two when blending; 4 bytes per voxel.
uint64_t frameVolumeBytes(const farm::JobSpec& job, const farm::VolumeInfo& info);

// What a rank may hold: job.memoryPerRank (farm-render --memory-per-rank)
// when set, else the node's MemAvailable over its ranks. Collective over `world`.
uint64_t memoryBudgetPerRank(const farm::JobSpec& job, MPI_Comm world);

// The choice resolveGroupSize makes, for `ranks` ranks with `budget` bytes each.
GroupSizeChoice groupSizeChoice(const farm::JobSpec& job, const farm::VolumeInfo& info, int ranks, uint64_t budget);

// Collective over `world` (it measures the memory per rank on each node).
int resolveGroupSize(const farm::JobSpec& job, const farm::VolumeSource& source, MPI_Comm world);

}  // namespace worker
