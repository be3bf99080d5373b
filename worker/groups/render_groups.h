// Render groups: R ranks split into groups of about g ranks. Inside a group
// the volume is decomposed (data-parallel); groups render different frames
// (frame-parallel). g = R is purely data-parallel, g = 1 purely frame-parallel.
// Frames are handed out dynamically by a work queue on world rank 0, so a
// faster group takes more frames (docs/compositing.md, "Render groups").
#pragma once

#include <mpi.h>

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

namespace worker {

struct GroupSizeChoice {
  int groupSize = 1;         // smallest group whose ranks can hold the volume
  int groups = 1;            // worldRanks / groupSize (sizes then differ by at most one)
  uint64_t bytesPerRank = 0; // volume bytes a rank holds at that size (memory_model.h)
  bool fits = true;          // false: even all ranks together exceed the budget
  std::string reason;        // one line for the log
};

// `heldBytes`: what one rank would hold of the volume alone (memory_model.h),
// shared by a group's ranks. Frame-parallel is the most efficient, so the
// smallest group that fits wins; forcedGroupSize > 0 overrides (clamped to
// [1, worldRanks]).
GroupSizeChoice chooseGroupSize(int worldRanks, uint64_t heldBytes, uint64_t memoryBudgetPerRank,
                                int forcedGroupSize = 0);

class RenderGroups {
 public:
  // Collective over `world`. Groups are contiguous blocks of world ranks, so
  // world rank 0 is the root of group 0.
  RenderGroups(MPI_Comm world, int groupSize);
  ~RenderGroups();  // frees the group communicator: destroy before MPI_Finalize
  RenderGroups(const RenderGroups&) = delete;
  RenderGroups& operator=(const RenderGroups&) = delete;

  // The groups of `ranks` ranks in groups of about `groupSize`, and the group of a rank.
  static int groupCountOf(int ranks, int groupSize);
  static int groupOf(int rank, int ranks, int groupSize);

  MPI_Comm world() const { return world_; }
  MPI_Comm group() const { return group_; }
  int worldRank() const { return worldRank_; }
  int groupIndex() const { return groupIndex_; }
  int groupCount() const { return groupCount_; }
  int groupSize() const { return groupSize_; }
  bool isGroupRoot() const { return rankInGroup_ == 0; }

 private:
  MPI_Comm world_, group_ = MPI_COMM_NULL;
  int worldRank_ = 0, groupIndex_ = 0, groupCount_ = 1, rankInGroup_ = 0, groupSize_ = 1;
};

struct FrameContext {
  int frame = 0;
  MPI_Comm group = MPI_COMM_NULL;  // all ranks of the group render this frame together
  // Lets world rank 0 answer other groups' requests during a long frame. Cheap,
  // safe from any thread: it does MPI only on the thread that runs the queue.
  std::function<void()> poll;
};

struct FrameQueueResult {
  std::vector<int> myFrames;                     // frames this rank's group rendered, in order
  std::vector<std::vector<int>> framesByGroup;   // on world rank 0 only: per group
};

// Renders frames 0..frameCount-1, each exactly once, by some group; collective
// over the world communicator. Every rank of a group calls renderFrame for the
// same frames in the same order. Group g starts with frame g without asking
// (no group waits for rank 0 at the start); after it, group roots ask rank 0
// for their next frame one frame ahead, so a request is answered while they
// render; rank 0 answers between its own frames and whenever its renderFrame
// calls ctx.poll().
FrameQueueResult runFrameQueue(const RenderGroups& groups, int frameCount,
                               const std::function<void(const FrameContext&)>& renderFrame);

}  // namespace worker
