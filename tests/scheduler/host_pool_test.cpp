// The local launcher's nodes (farm-scheduler --hosts): slots per node, which
// task holds which, and lost nodes in quarantine; the job store's choice of
// a task when the nodes left hold fewer ranks than it asks for.
#include <gtest/gtest.h>

#include "scheduler/host_pool.h"
#include "scheduler/job_store.h"
#include "scheduler/local_launcher.h"

using namespace scheduler;

TEST(HostPool, ParsesAndWritesHostLists) {
  const auto hosts = parseHosts("node1:2,node2:3,head");
  ASSERT_EQ(hosts.size(), 3u);
  EXPECT_EQ(hosts[1], (std::pair<std::string, int>{"node2", 3}));
  EXPECT_EQ(hosts[2].second, 1);
  EXPECT_EQ(hostsText(hosts), "node1:2,node2:3,head:1");
  EXPECT_TRUE(parseHosts("").empty());
  for (const char* bad : {"node1:0", "node1:x", ":2", "node1:2,node1:1", "node1:"})
    EXPECT_THROW(parseHosts(bad), std::invalid_argument) << bad;
}

TEST(HostPool, ATaskTakesOneNodeWhenOneHasRoomElseTheFreestFirst) {
  HostPool pool(parseHosts("node1:2,node2:2,node3:4"), 60);
  EXPECT_EQ(pool.capacity(0), 8);
  // Best fit: the node with the fewest slots to spare that holds the task.
  EXPECT_EQ(hostsText(*pool.take("a", 2, 0)), "node1:2");
  EXPECT_EQ(hostsText(*pool.take("b", 2, 0)), "node2:2");
  EXPECT_EQ(hostsText(*pool.take("c", 3, 0)), "node3:3");
  EXPECT_EQ(pool.freeSlots(0), 1);
  EXPECT_FALSE(pool.take("d", 2, 0));
  pool.give("a");
  pool.give("c");
  // Six ranks on no single node: the freest nodes first.
  EXPECT_EQ(hostsText(*pool.take("e", 6, 0)), "node3:4,node1:2");
  pool.give("b");
  pool.give("e");
  EXPECT_EQ(pool.freeSlots(0), 8);
}

TEST(HostPool, ALostNodeTakesNoTaskUntilItsQuarantineEnds) {
  HostPool pool(parseHosts("node1:2,node2:2"), 60);
  pool.markLost("node2", 100);
  EXPECT_TRUE(pool.isLost("node2", 159));
  EXPECT_EQ(pool.capacity(120), 2);
  EXPECT_EQ(pool.lostNodes(120), std::vector<std::string>{"node2"});
  EXPECT_FALSE(pool.take("big", 4, 120));
  EXPECT_EQ(hostsText(*pool.take("small", 2, 120)), "node1:2");
  pool.give("small");
  EXPECT_FALSE(pool.isLost("node2", 160));
  EXPECT_EQ(pool.capacity(160), 4);
  EXPECT_EQ(hostsText(*pool.take("big", 4, 160)), "node1:2,node2:2");
  // Without --hosts (Slurm) the pool still remembers lost nodes.
  HostPool none({}, 30);
  none.markLost("node7", 0);
  EXPECT_EQ(none.lostNodes(10), std::vector<std::string>{"node7"});
  EXPECT_TRUE(none.lostNodes(31).empty());
}

TEST(HostPool, TheRshAgentIsFoundInMpirunsOptions) {
  EXPECT_EQ(rshAgentOf({"--bind-to", "none", "--mca", "plm_rsh_agent", "/x/agent", "--mca", "btl", "tcp"}), "/x/agent");
  EXPECT_EQ(rshAgentOf({"-mca", "plm_rsh_agent", "ssh"}), "ssh");
  EXPECT_EQ(rshAgentOf({"--bind-to", "none"}), "");
}

TEST(JobStoreNodes, ATaskLargerThanTheNodesLeftRunsOnWhatIsLeft) {
  JobStore store(":memory:");
  NewJob j;
  j.owner = "alice", j.requestId = "r1", j.name = "big", j.kind = "video", j.unit = "frames", j.result = "big.mkv";
  j.total = 10;
  j.tasks.push_back({TaskKind::Render, 0, 9, 10, 4, "big.mkv"});
  store.submit(j, 0);
  EXPECT_FALSE(store.nextRunnable(2)) << "4 ranks do not fit in 2 free";
  const auto t = store.nextRunnable(2, 2);
  ASSERT_TRUE(t) << "with only 2 ranks' capacity left it runs on 2";
  EXPECT_EQ(t->ranks, 4);
}
