#include "worker/groups/job_groups.h"

#include <spdlog/spdlog.h>

namespace worker {

uint64_t volumeHeldBytes(const farm::JobSpec& job, const farm::VolumeInfo& info, int timesteps) {
  return heldVolumeBytes(double(info.dims.volume()), stepsHeld(job.effects.timeBlend, timesteps) * layersPerStep(job));
}

MemoryBudget memoryBudget(const farm::JobSpec& job, MPI_Comm world) {
  if (job.memoryPerRank == 0) return measureMemoryBudget(world);
  MemoryBudget b;
  b.perRank = job.memoryPerRank;
  return b;
}

GroupSizeChoice groupSizeChoice(const farm::JobSpec& job, const farm::VolumeInfo& info, int timesteps, int ranks,
                                uint64_t budget) {
  return chooseGroupSize(ranks, volumeHeldBytes(job, info, timesteps), budget, job.groupSize);
}

int resolveGroupSize(const farm::JobSpec& job, const farm::VolumeSource& source, MPI_Comm world) {
  int ranks = 1, rank = 0;
  MPI_Comm_size(world, &ranks);
  MPI_Comm_rank(world, &rank);
  const MemoryBudget budget = memoryBudget(job, world);
  const GroupSizeChoice c = groupSizeChoice(job, source.info(), source.timesteps(), ranks, budget.perRank);
  if (rank == 0)
    spdlog::info("render groups: {} group{} of {} rank{} ({}; {})", c.groups, c.groups == 1 ? "" : "s", c.groupSize,
                 c.groupSize == 1 ? "" : "s", c.reason,
                 budget.node.empty() ? "--memory-per-rank" : "the least: " + budget.text());
  return c.groupSize;
}

}  // namespace worker
