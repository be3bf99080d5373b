// Errors before work: everything about a job that can be checked before
// rendering is checked before rendering, on every rank (docs/job-format.md,
// "Errors before work"):
//   - the output: its extension agrees with the job, its folder exists and
//     takes new files (world rank 0, which writes it; every rank for a
//     samples job, whose group roots write into the folder), and across nodes
//     every node sees that folder, the same one (outputSeenByEveryNode);
//   - the dataset: every time step's file opens and holds the grid, and the
//     steps agree in size (every rank, each reads its own part later);
//   - the samples layout;
//   - the memory: what a rank will hold against what it has;
//   - shared-memory compositing asked for by name: every render group on one node.
// A user error prints one line, "farm-render: error: ...", from the lowest
// rank that found one; every rank learns the verdict (MPI_Allreduce) and
// returns normally, so the caller finalises MPI and exits with code 2, no
// MPI_Abort. Failures in the middle of a job still abort (failure.h).
#pragma once

#include <mpi.h>

#include <cstdint>
#include <memory>
#include <optional>
#include <string>

#include "farm/job/job_spec.h"
#include "farm/volume/volume_source.h"

namespace worker {

constexpr int kUserErrorExitCode = 2;

// What one rank will hold while it renders (worker/groups/memory_model.h).
struct RankMemory {
  int groupSize = 1;         // ranks that share one frame's volume
  uint64_t volumeBytes = 0;  // its share of the volume's time steps: padding and ghost layers included
  uint64_t imageBytes = 0;   // partial images and compositing buffers of one frame
  uint64_t total() const { return volumeBytes + imageBytes; }
};

// The estimate for `job` on `ranks` ranks with `budget` bytes each, and the
// render-group size the job will use (the image job renders on all ranks).
RankMemory estimateRankMemory(const farm::JobSpec& job, const farm::VolumeInfo& info, int timesteps, int ranks,
                              uint64_t budget);

// "" when `job` fits in `budget` bytes per rank (0: unknown, anything fits);
// else the message, with the group size or the number of ranks that would fit.
// `budgetSource` says where the budget came from.
std::string memoryProblem(const farm::JobSpec& job, const farm::VolumeInfo& info, int timesteps, int ranks,
                          uint64_t budget, const std::string& budgetSource);

class NodeLayout;

// "" unless the job asks for shared-memory compositing by name and a render
// group of `groupSize` ranks of `nodes` spans nodes; else the message, with
// the group and its nodes.
std::string compositingProblem(const farm::JobSpec& job, int groupSize, const NodeLayout& nodes);

// Across nodes (collective over `world`): every node's leader checks the
// output as rank 0 does, and sees the file rank 0 leaves in its folder (the
// same storage, not a folder of the same name); false after the error line
// was printed, naming the nodes that do not see it.
bool outputSeenByEveryNode(const farm::JobSpec& job, const std::string& output, const NodeLayout& layout,
                           MPI_Comm world);

// Collective over `world`. The job's volume source when every check passed on
// every rank; nullopt after the error line was printed. An empty `output`
// is not checked (farm-render --estimate writes no job output).
std::optional<std::shared_ptr<const farm::VolumeSource>> prepareJob(const farm::JobSpec& job, const std::string& output,
                                                                    MPI_Comm world);

}  // namespace worker
