// Render groups: sizes from memory, and the dynamic frame queue renders every
// frame exactly once, with a faster group taking more frames, and no group
// waiting for world rank 0 to begin.
#include "worker/groups/node_memory.h"
#include "worker/groups/render_groups.h"

#include <gtest/gtest.h>
#include <mpi.h>

#include <algorithm>
#include <utility>
#include <chrono>
#include <thread>

using namespace worker;

namespace {
int worldSize() {
  int s = 1;
  MPI_Comm_size(MPI_COMM_WORLD, &s);
  return s;
}
int worldRank() {
  int r = 0;
  MPI_Comm_rank(MPI_COMM_WORLD, &r);
  return r;
}

// Works for `ms` milliseconds, answering the queue meanwhile (as a renderer should).
void work(const FrameContext& ctx, int ms) {
  const auto end = std::chrono::steady_clock::now() + std::chrono::milliseconds(ms);
  while (std::chrono::steady_clock::now() < end) {
    ctx.poll();
    std::this_thread::sleep_for(std::chrono::microseconds(500));
  }
}

void expectEveryFrameOnce(const FrameQueueResult& r, int frames, int groups) {
  if (worldRank() != 0) return;
  EXPECT_EQ(int(r.framesByGroup.size()), groups);
  std::vector<int> seen(size_t(frames), 0);
  for (const auto& list : r.framesByGroup)
    for (int f : list) {
      EXPECT_TRUE(f >= 0 && f < frames);
      if (f >= 0 && f < frames) ++seen[size_t(f)];
    }
  for (int f = 0; f < frames; ++f) EXPECT_EQ(seen[size_t(f)], 1) << "frame " << f;
}
}  // namespace

TEST(RenderGroups, GroupSizeFromMemory) {
  const uint64_t MiB = 1 << 20;
  EXPECT_EQ(chooseGroupSize(8, 100 * MiB, 1000 * MiB).groupSize, 1);  // fits one rank: frame-parallel
  EXPECT_EQ(chooseGroupSize(8, 1500 * MiB, 400 * MiB).groupSize, 4);  // 1500 MiB needs 4 ranks
  const GroupSizeChoice tooBig = chooseGroupSize(4, 10000 * MiB, 100 * MiB);
  EXPECT_EQ(tooBig.groupSize, 4);
  EXPECT_FALSE(tooBig.fits);
  EXPECT_EQ(chooseGroupSize(8, 1, 1000 * MiB, 8).groupSize, 8);  // forced: data-parallel
  EXPECT_EQ(chooseGroupSize(6, 1500 * MiB, 400 * MiB).groups, 1);
  EXPECT_GT(memAvailableBytes(), 0u);
  const MemoryBudget b = measureMemoryBudget(MPI_COMM_WORLD);
  EXPECT_GT(b.perRank, 0u);
  EXPECT_EQ(b.perRank, b.nodeBytes / uint64_t(b.ranksOnNode));
  EXPECT_GE(b.ranksOnNode, 1);
  EXPECT_FALSE(b.node.empty());
  EXPECT_NE(b.text().find(b.node + ": "), std::string::npos) << b.text();
}

TEST(RenderGroups, LayoutOfGroups) {
  for (int g = 1; g <= worldSize(); ++g) {
    RenderGroups groups(MPI_COMM_WORLD, g);
    EXPECT_EQ(groups.groupCount(), std::max(1, worldSize() / g));
    EXPECT_GE(groups.groupSize(), g);
    if (worldRank() == 0) {
      EXPECT_TRUE(groups.isGroupRoot());
    }
    int groupRanks = 0;
    MPI_Comm_size(groups.group(), &groupRanks);
    EXPECT_EQ(groupRanks, groups.groupSize());
  }
}

TEST(RenderGroups, EveryFrameExactlyOnceForEveryGroupSize) {
  for (int g = 1; g <= worldSize(); ++g) {
    RenderGroups groups(MPI_COMM_WORLD, g);
    const int frames = 23;
    const FrameQueueResult r = runFrameQueue(groups, frames, [&](const FrameContext& ctx) {
      // A collective inside the group, as compositing would do.
      int one = 1, sum = 0;
      MPI_Allreduce(&one, &sum, 1, MPI_INT, MPI_SUM, ctx.group);
      EXPECT_EQ(sum, groups.groupSize());
      work(ctx, 1);
    });
    expectEveryFrameOnce(r, frames, groups.groupCount());
    // Every rank of a group saw the same frames.
    int n = int(r.myFrames.size()), rootN = n;
    MPI_Bcast(&rootN, 1, MPI_INT, 0, groups.group());
    EXPECT_EQ(n, rootN);
  }
}

TEST(RenderGroups, FasterGroupTakesMoreFrames) {
  if (worldSize() < 2) GTEST_SKIP() << "needs two groups";
  RenderGroups groups(MPI_COMM_WORLD, 1);  // frame-parallel
  const int frames = 40;
  const int slowGroup = groups.groupCount() - 1;
  const FrameQueueResult r = runFrameQueue(groups, frames, [&](const FrameContext& ctx) {
    work(ctx, groups.groupIndex() == slowGroup ? 60 : 6);
  });
  expectEveryFrameOnce(r, frames, groups.groupCount());
  if (worldRank() == 0) {
    for (int g = 0; g < groups.groupCount(); ++g) {
      if (g == slowGroup) continue;
      EXPECT_GT(r.framesByGroup[size_t(g)].size(), 2 * r.framesByGroup[size_t(slowGroup)].size()) << "group " << g;
    }
  }
  // And when world rank 0 is in the slow group.
  const FrameQueueResult s = runFrameQueue(groups, frames, [&](const FrameContext& ctx) {
    work(ctx, groups.groupIndex() == 0 ? 60 : 6);
  });
  expectEveryFrameOnce(s, frames, groups.groupCount());
  if (worldRank() == 0) {
    for (int g = 1; g < groups.groupCount(); ++g) {
      EXPECT_GT(s.framesByGroup[size_t(g)].size(), 2 * s.framesByGroup[0].size()) << "group " << g;
    }
  }
}

TEST(RenderGroups, FewerFramesThanGroupsAreEachRenderedOnce) {
  RenderGroups groups(MPI_COMM_WORLD, 1);
  for (int frames = 0; frames <= groups.groupCount() + 1; ++frames) {
    const FrameQueueResult r = runFrameQueue(groups, frames, [&](const FrameContext& ctx) { work(ctx, 1); });
    expectEveryFrameOnce(r, frames, groups.groupCount());
  }
}

// At a chunk's start world rank 0 checks and renders its first frame without
// polling the queue (the renderer's frame is one call): every other group root
// must begin its own first frame meanwhile, not wait for rank 0's grant. Rank
// 0's first frame here ends only when every other root has begun a frame (or
// after 5 s, which fails the test).
TEST(RenderGroups, EveryGroupBeginsWithoutWaitingForRankZero) {
  if (worldSize() < 2) GTEST_SKIP() << "needs two groups";
  RenderGroups groups(MPI_COMM_WORLD, 1);  // frame-parallel: every rank a root
  MPI_Comm word;  // "I have begun", apart from the queue's messages
  MPI_Comm_dup(MPI_COMM_WORLD, &word);
  const int others = groups.groupCount() - 1;
  int heard = 0, sent = 0;
  bool first = true;
  double waited = 0;
  const FrameQueueResult r = runFrameQueue(groups, 4 * groups.groupCount(), [&](const FrameContext&) {
    if (!std::exchange(first, false)) return;
    if (worldRank() != 0) {
      int me = worldRank();
      MPI_Send(&me, 1, MPI_INT, 0, 0, word), ++sent;
      return;
    }
    const auto start = std::chrono::steady_clock::now();
    while (heard < others && std::chrono::steady_clock::now() - start < std::chrono::seconds(5)) {
      int flag = 0;
      MPI_Iprobe(MPI_ANY_SOURCE, 0, word, &flag, MPI_STATUS_IGNORE);
      if (!flag) {
        std::this_thread::sleep_for(std::chrono::milliseconds(1));
        continue;
      }
      int who = 0;
      MPI_Recv(&who, 1, MPI_INT, MPI_ANY_SOURCE, 0, word, MPI_STATUS_IGNORE);
      ++heard;
    }
    waited = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  });
  // The words that came after rank 0's wait, so none is left behind.
  int allSent = 0;
  MPI_Reduce(&sent, &allSent, 1, MPI_INT, MPI_SUM, 0, word);
  for (int n = heard; worldRank() == 0 && n < allSent; ++n) {
    int who = 0;
    MPI_Recv(&who, 1, MPI_INT, MPI_ANY_SOURCE, 0, word, MPI_STATUS_IGNORE);
  }
  MPI_Comm_free(&word);
  expectEveryFrameOnce(r, 4 * groups.groupCount(), groups.groupCount());
  if (worldRank() != 0) return;
  EXPECT_EQ(heard, others) << "rank 0 waited " << waited << " s in its first frame for the other roots to begin";
  EXPECT_LT(waited, 4.0);
  for (int g = 0; g < groups.groupCount(); ++g) {
    ASSERT_FALSE(r.framesByGroup[size_t(g)].empty()) << "group " << g;
    EXPECT_EQ(r.framesByGroup[size_t(g)].front(), g) << "group " << g << "'s first frame";
  }
}
