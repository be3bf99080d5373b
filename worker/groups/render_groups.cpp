#include "worker/groups/render_groups.h"

#include "worker/compositing/mpi_waiting.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <thread>

namespace worker {

namespace {
constexpr int kRequestTag = 0x7700;
constexpr int kGrantTag = 0x7701;
constexpr int kNoMoreFrames = -1;
}  // namespace

GroupSizeChoice chooseGroupSize(int worldRanks, uint64_t heldBytes, uint64_t budget, int forced) {
  if (worldRanks < 1) throw std::invalid_argument("chooseGroupSize: worldRanks must be >= 1");
  GroupSizeChoice c;
  const double need = double(heldBytes);
  std::ostringstream why;
  if (forced > 0) {
    c.groupSize = std::min(forced, worldRanks);
    why << "group size " << c.groupSize << " forced";
  } else {
    const double minimum = budget > 0 ? std::ceil(need / double(budget)) : double(worldRanks);
    c.groupSize = int(std::clamp(minimum, 1.0, double(worldRanks)));
    why << "group size " << c.groupSize << ": " << uint64_t(need / 1048576) << " MiB of volume, "
        << budget / 1048576 << " MiB per rank";
  }
  c.groups = std::max(1, worldRanks / c.groupSize);
  c.bytesPerRank = uint64_t(need / c.groupSize);
  c.fits = budget == 0 || c.bytesPerRank <= budget;
  if (!c.fits) why << " (does not fit: " << c.bytesPerRank / 1048576 << " MiB per rank)";
  c.reason = why.str();
  return c;
}

int RenderGroups::groupCountOf(int ranks, int groupSize) { return std::max(1, ranks / std::clamp(groupSize, 1, ranks)); }

int RenderGroups::groupOf(int rank, int ranks, int groupSize) {
  // Contiguous blocks whose sizes differ by at most one.
  return int(int64_t(rank) * groupCountOf(ranks, groupSize) / ranks);
}

RenderGroups::RenderGroups(MPI_Comm world, int groupSize) : world_(world) {
  int ranks = 1;
  MPI_Comm_size(world, &ranks);
  MPI_Comm_rank(world, &worldRank_);
  groupSize = std::clamp(groupSize, 1, ranks);
  groupCount_ = groupCountOf(ranks, groupSize);
  groupIndex_ = groupOf(worldRank_, ranks, groupSize);
  MPI_Comm_split(world, groupIndex_, worldRank_, &group_);
  MPI_Comm_rank(group_, &rankInGroup_);
  MPI_Comm_size(group_, &groupSize_);
}

RenderGroups::~RenderGroups() {
  int finalized = 0;
  MPI_Finalized(&finalized);
  if (!finalized && group_ != MPI_COMM_NULL) MPI_Comm_free(&group_);
}

namespace {

// Group g's first frame is frame g, its own without asking (kNoMoreFrames when
// there are fewer frames than groups): at a queue's start rank 0 is not
// polling yet (it is in its own first frame, whose check comes first), so a
// root that asked for its first frame would wait for all of that. The
// queue hands out the frames after them.
int firstFrameOf(int group, int frameCount) { return group < frameCount ? group : kNoMoreFrames; }

// The queue on world rank 0: hands out frame numbers after the groups' first
// ones, one -1 per remote root.
class FrameServer {
 public:
  FrameServer(MPI_Comm world, int frameCount, int groups)
      : world_(world),
        frameCount_(frameCount),
        remoteRoots_(groups - 1),
        next_(std::min(groups, frameCount)),
        thread_(std::this_thread::get_id()) {}

  int takeLocal() { return next_ < frameCount_ ? next_++ : kNoMoreFrames; }

  // Answers pending requests; with `block`, waits until every remote root is done.
  void serve(bool block) {
    if (std::this_thread::get_id() != thread_) return;  // only the MPI thread talks MPI
    while (remoteRoots_ > 0) {
      int flag = 0;
      MPI_Status status;
      if (block) {
        probe(true, MPI_ANY_SOURCE, kRequestTag, world_, status);  // the others' last frames: asleep
        flag = 1;
      } else {
        MPI_Iprobe(MPI_ANY_SOURCE, kRequestTag, world_, &flag, &status);
      }
      if (!flag) return;
      int group = 0;
      MPI_Recv(&group, 1, MPI_INT, status.MPI_SOURCE, kRequestTag, world_, MPI_STATUS_IGNORE);
      int grant = takeLocal();
      if (grant == kNoMoreFrames) --remoteRoots_;
      // The requester posted its receive before asking: this send cannot block.
      MPI_Send(&grant, 1, MPI_INT, status.MPI_SOURCE, kGrantTag, world_);
    }
  }

 private:
  MPI_Comm world_;
  int frameCount_, remoteRoots_, next_;
  std::thread::id thread_;
};

// A remote group root's request for its next frame, in flight while it renders.
class FrameRequest {
 public:
  FrameRequest(MPI_Comm world, int group) : world_(world), group_(group) {}
  void post() {
    MPI_Irecv(&grant_, 1, MPI_INT, 0, kGrantTag, world_, &request_);
    MPI_Send(&group_, 1, MPI_INT, 0, kRequestTag, world_);
  }
  int wait() {
    waitRequest(true, request_);  // answered during our frame, or after rank 0's (the last): asleep
    return grant_;
  }

 private:
  MPI_Comm world_;
  int group_, grant_ = kNoMoreFrames;
  MPI_Request request_ = MPI_REQUEST_NULL;
};

}  // namespace

FrameQueueResult runFrameQueue(const RenderGroups& groups, int frameCount,
                               const std::function<void(const FrameContext&)>& renderFrame) {
  if (groups.worldRank() == 0 && !groups.isGroupRoot())
    throw std::logic_error("runFrameQueue: world rank 0 must be the root of its group");
  // A communicator of its own per call: rank 0 probes for requests from any
  // source, and a root that already left the previous call (its part of the
  // final gather completes eagerly) may send its next request early.
  MPI_Comm world;
  MPI_Comm_dup(groups.world(), &world);
  FrameQueueResult result;
  FrameContext ctx;
  ctx.group = groups.group();
  ctx.poll = [] {};

  if (groups.worldRank() == 0) {
    FrameServer server(world, frameCount, groups.groupCount());
    ctx.poll = [&server] { server.serve(false); };
    for (int frame = firstFrameOf(0, frameCount);;) {
      MPI_Bcast(&frame, 1, MPI_INT, 0, groups.group());
      if (frame == kNoMoreFrames) break;
      ctx.frame = frame;
      renderFrame(ctx);
      result.myFrames.push_back(frame);
      server.serve(false);
      frame = server.takeLocal();
    }
    server.serve(true);
  } else if (groups.isGroupRoot()) {
    FrameRequest request(world, groups.groupIndex());
    request.post();  // for the frame after its first: answered while it renders that one
    int frame = firstFrameOf(groups.groupIndex(), frameCount);
    if (frame == kNoMoreFrames) frame = request.wait();  // none of its own: the queue says there are none
    for (;;) {
      MPI_Bcast(&frame, 1, MPI_INT, 0, groups.group());
      if (frame == kNoMoreFrames) break;
      ctx.frame = frame;
      renderFrame(ctx);
      result.myFrames.push_back(frame);
      frame = request.wait();
      if (frame != kNoMoreFrames) request.post();  // ask for the next one now: it arrives while we render
    }
  } else {
    for (;;) {
      int frame = kNoMoreFrames;
      MPI_Bcast(&frame, 1, MPI_INT, 0, groups.group());
      if (frame == kNoMoreFrames) break;
      ctx.frame = frame;
      renderFrame(ctx);
      result.myFrames.push_back(frame);
    }
  }

  // Collect each group's list at world rank 0 (group roots report, others send nothing).
  int ranks = 1;
  MPI_Comm_size(world, &ranks);
  std::vector<int> report;
  if (groups.isGroupRoot()) {
    report.push_back(groups.groupIndex());
    report.insert(report.end(), result.myFrames.begin(), result.myFrames.end());
  }
  int count = int(report.size());
  std::vector<int> counts(size_t(ranks), 0), displs(size_t(ranks), 0);
  // Asleep: the first rank here waits for the others' last frames (mpi_waiting.h).
  MPI_Request gathered = MPI_REQUEST_NULL;
  MPI_Igather(&count, 1, MPI_INT, counts.data(), 1, MPI_INT, 0, world, &gathered);
  waitRequest(true, gathered);
  std::vector<int> all;
  if (groups.worldRank() == 0) {
    for (int r = 1; r < ranks; ++r) displs[size_t(r)] = displs[size_t(r - 1)] + counts[size_t(r - 1)];
    all.resize(size_t(displs.back() + counts.back()));
  }
  MPI_Igatherv(report.data(), count, MPI_INT, all.data(), counts.data(), displs.data(), MPI_INT, 0, world, &gathered);
  waitRequest(true, gathered);
  if (groups.worldRank() == 0) {
    result.framesByGroup.resize(size_t(groups.groupCount()));
    for (int r = 0; r < ranks; ++r) {
      if (counts[size_t(r)] == 0) continue;
      const int* p = all.data() + displs[size_t(r)];
      result.framesByGroup[size_t(p[0])].assign(p + 1, p + counts[size_t(r)]);
    }
  }
  MPI_Comm_free(&world);
  return result;
}

}  // namespace worker
