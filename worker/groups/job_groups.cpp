#include "worker/groups/job_groups.h"

#include <spdlog/spdlog.h>

#include "worker/groups/render_groups.h"

namespace worker {

int resolveGroupSize(const farm::JobSpec& job, const farm::VolumeSource& source, MPI_Comm world) {
  int ranks = 1, rank = 0;
  MPI_Comm_size(world, &ranks);
  MPI_Comm_rank(world, &rank);
  // One frame needs one time step, or two when blending; 4 bytes per voxel.
  const uint64_t bytes = uint64_t(source.info().dims.volume()) * 4u * (job.effects.timeBlend ? 2u : 1u);
  const uint64_t budget = defaultMemoryBudgetPerRank(world);
  const GroupSizeChoice c = chooseGroupSize(ranks, bytes, budget, job.groupSize);
  if (rank == 0)
    spdlog::info("render groups: {} group{} of {} rank{} ({})", c.groups, c.groups == 1 ? "" : "s", c.groupSize,
                 c.groupSize == 1 ? "" : "s", c.reason);
  return c.groupSize;
}

}  // namespace worker
