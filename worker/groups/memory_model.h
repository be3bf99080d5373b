// One model of what a rank holds while it renders, used by every part that
// plans with memory: the render-group size (job_groups.h), the per-view
// balancer's free nodes (frame_renderer.cpp), the memory check before work
// (worker/jobs/job_preflight.h) and the prefetch. docs/compositing.md,
// "Memory per rank", has the peaks it is checked against
// (tests/worker/memory_model_mpi_test.cpp).
#pragma once

#include <cstdint>

#include "farm/core/bounds.h"
#include "farm/job/job_spec.h"
#include "farm/volume/brick_volume.h"

namespace worker {

// Time steps a renderer holds at once: the steps of one frame, which its
// cache keeps (two for a blend of a series, else one; it drops the oldest
// before it loads another). A prefetch holds one more, only where the budget
// has room for it (checked as it goes, FrameRenderer::enablePrefetch).
inline int stepsHeld(bool timeBlend, int timesteps) { return timeBlend && timesteps > 1 ? 2 : 1; }

// Bytes of one step of a region of voxels, as the brick pool stores it: the
// bricks that cover the region, each 9^3 float32 (8^3 and a one-voxel apron).
// Dense data; a sparse .vdb stores fewer bricks (an upper bound there).
inline uint64_t stepBytes(const farm::Bounds3i& voxels) {
  if (voxels.empty()) return 0;
  const auto bricks = [&](int a) {
    return uint64_t((voxels.hi[a] + farm::kBrickSize - 1) / farm::kBrickSize - voxels.lo[a] / farm::kBrickSize);
  };
  constexpr uint64_t kBrickBytes = uint64_t(farm::kBrickSize + 1) * (farm::kBrickSize + 1) * (farm::kBrickSize + 1) * 4;
  return bricks(0) * bricks(1) * bricks(2) * kBrickBytes;
}

// Where the region is not known yet (a share of the volume for the group
// size): 4 bytes a voxel, 1.5 for the bricks' apron (9^3 / 8^3 = 1.42) and
// ghost layers.
constexpr double kHeldBytesPerVoxel = 4.0 * 1.5;
inline uint64_t stepBytes(double voxels) { return uint64_t(voxels * kHeldBytesPerVoxel); }

// Layers of bricks a step holds: its values and, for shading with a
// precomputed gradient (farm/volume/gradient_bricks.h), the gradient channel:
// one word a voxel in the same layout. An upper bound: the channel holds only
// the bricks frames shaded (the rank's bricks its tables do not make
// transparent, built on first need) whose gradient is not zero everywhere,
// which no plan knows before the views and tables.
inline int layersPerStep(const farm::JobSpec& job) {
  return job.effects.shading == farm::Shading::Phong && job.effects.gradient == farm::Gradient::Precomputed ? 2 : 1;
}

// What a rank holds of the volume: `steps` steps (stepsHeld) of its region,
// each of layersPerStep layers.
inline uint64_t heldVolumeBytes(const farm::Bounds3i& region, int steps) { return stepBytes(region) * uint64_t(steps); }
inline uint64_t heldVolumeBytes(double voxels, int steps) { return stepBytes(voxels) * uint64_t(steps); }

// Partial images and compositing buffers of one width x height frame: a float
// RGBA partial, the pieces received while compositing, the composite.
inline uint64_t frameBufferBytes(int width, int height) { return 3 * uint64_t(width) * uint64_t(height) * 16; }

// What farm-render's processes use before they hold any volume (a warm
// session's ranks, as its figure counts them: worker/serve/session_memory.h):
// the libraries' resident text, which the ranks on a node share, once per
// node; and each rank's own heap, threads' stacks and MPI buffers. Measured
// on Debian 12 (OpenVDB, Embree, TBB, Open MPI, FFmpeg): 63 MiB of libraries
// resident in each rank, 11-15 MiB of a rank's own (docs/scheduler.md,
// "Memory budget per node"; tests/scheduler/warm_session_test.cpp checks it).
constexpr uint64_t kNodeLibraryBytes = uint64_t(64) << 20;
constexpr uint64_t kRankBaseBytes = uint64_t(16) << 20;

// What `ranks` ranks on one node use, each holding `perRank` besides its base
// (heldVolumeBytes + frameBufferBytes).
inline uint64_t nodeBytes(int ranks, uint64_t perRank) {
  return kNodeLibraryBytes + uint64_t(ranks) * (kRankBaseBytes + perRank);
}

}  // namespace worker
