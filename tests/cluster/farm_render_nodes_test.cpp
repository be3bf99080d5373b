// farm-render across the simulated nodes, as an HPC user runs it with
// mpirun: a render group of 2 nodes x 2 ranks composites in two levels and
// gives the one-rank image; shared memory asked for by name across nodes is
// refused before any frame.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdlib>

#include "farm/image/image_io.h"
#include "tests/cluster/cluster.h"

using namespace farmtest;

namespace {

std::string imageJob(const std::string& compositing) {
  return R"(<?xml version="1.0" encoding="UTF-8"?>
<job kind="image" name="across">
  <dataset source="gen:marschner-lobb" resolution="48"/>
  <quality step="1"/>
  <compositing )" + compositing + R"(/>
  <image width="96" height="72" format="png"/>
  <keyframe azimuth="30" zenith="60"/>
</job>
)";
}

}  // namespace

TEST(FarmRenderAcrossNodes, AnImageOnTwoNodesIsTheOneRankImage) {
  REQUIRE_CLUSTER();
  const fs::path dir = fs::temp_directory_path() / ("across-" + std::to_string(getpid()));
  fs::create_directories(dir);
  writeFile(dir / "job.xml", imageJob(R"(strategy="auto")"));
  const Outcome r = run(cluster.mpirun("node1:2,node2:2", {program("worker/farm-render"), (dir / "job.xml").string(), "-o",
                                                          (dir / "nodes.png").string(), "--threads", "1",
                                                          "--log-level", "debug"}));
  ASSERT_EQ(r.exitCode, 0) << r.err;
  EXPECT_NE(r.out.find("composite (two-level)"), std::string::npos) << "auto across nodes: two levels\n" << r.out;
  const Outcome one = run({program("worker/farm-render"), (dir / "job.xml").string(), "-o", (dir / "one.png").string()});
  ASSERT_EQ(one.exitCode, 0) << one.err;
  // Within 1/255 in float: the 8-bit images within one step.
  EXPECT_LE(maxChannelDifference(farm::readPng((dir / "nodes.png").string()), farm::readPng((dir / "one.png").string())), 1);
  fs::remove_all(dir);
}

TEST(FarmRenderAcrossNodes, SharedMemoryAcrossNodesIsRefusedBeforeAnyFrame) {
  REQUIRE_CLUSTER();
  const fs::path dir = fs::temp_directory_path() / ("shm-" + std::to_string(getpid()));
  fs::create_directories(dir);
  writeFile(dir / "job.xml", imageJob(R"(strategy="shared-memory")"));
  const Outcome r = run(cluster.mpirun("node1:2,node2:2", {program("worker/farm-render"), (dir / "job.xml").string(),
                                                          "-o", (dir / "still.png").string(), "--threads", "1"}));
  EXPECT_EQ(r.exitCode, 2) << r.err;
  // One line, from one rank: the file and line, the group and its nodes.
  const std::string expected = "farm-render: error: " + (dir / "job.xml").string() +
                               ":5: <compositing strategy=\"shared-memory\"> needs every rank of a render group on one "
                               "node, but render group 0 has ranks on node1 and node2";
  EXPECT_NE(r.err.find(expected), std::string::npos) << r.err;
  size_t lines = 0;
  for (size_t at = r.err.find("farm-render: error:"); at != std::string::npos; at = r.err.find("farm-render: error:", at + 1))
    ++lines;
  EXPECT_EQ(lines, 1u) << r.err;
  EXPECT_EQ(r.err.find("rank 0 failed"), std::string::npos) << "refused, not a rank failure: " << r.err;
  EXPECT_FALSE(fs::exists(dir / "still.png"));
  // The same through the command line, and on one node it is fine.
  writeFile(dir / "auto.xml", imageJob(R"(strategy="auto")"));
  const Outcome cli = run(cluster.mpirun("node1:1,node2:1", {program("worker/farm-render"), (dir / "auto.xml").string(),
                                                            "-o", (dir / "cli.png").string(), "--compositing",
                                                            "shared-memory"}));
  EXPECT_EQ(cli.exitCode, 2);
  EXPECT_NE(cli.err.find("farm-render: error: --compositing shared-memory needs every rank of a render group on one node"),
            std::string::npos)
      << cli.err;
  const Outcome oneNode = run(cluster.mpirun("node2:2", {program("worker/farm-render"), (dir / "job.xml").string(), "-o",
                                                        (dir / "node2.png").string(), "--threads", "1"}));
  EXPECT_EQ(oneNode.exitCode, 0) << oneNode.err;
  EXPECT_TRUE(fs::exists(dir / "node2.png"));
  fs::remove_all(dir);
}

// Each node's memory is its own (a memory cgroup, set-node --memory) shared by
// the ranks on it: the budget is the least share, and the node that sets it
// is named, in the refusal and in the log of render groups.
TEST(FarmRenderAcrossNodes, TheMemoryBudgetIsPerNodeAndNamesTheNodeThatIsShort) {
  REQUIRE_CLUSTER();
  const fs::path dir = fs::temp_directory_path() / ("memory-" + std::to_string(getpid()));
  fs::create_directories(dir);
  // 256^3 floats in bricks: 96 MiB a rank for groups of one; node2 has 300 MiB for 3 ranks.
  writeFile(dir / "big.xml", R"(<job kind="video"><dataset source="gen:taylor-green" resolution="256"/>
    <compositing group-size="1"/><video width="32" height="32" fps="10" duration="0.2"/><keyframe/></job>)");
  cluster.command({"set-node", "node2", "--memory", "300M"});
  const Outcome r = run(cluster.mpirun("node1:1,node2:3", {program("worker/farm-render"), (dir / "big.xml").string(), "-o",
                                                          (dir / "big.mkv").string(), "--threads", "1"}));
  EXPECT_EQ(r.exitCode, 2) << r.err;
  EXPECT_NE(r.err.find("farm-render: error: not enough memory: a rank would hold about"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("(node2: "), std::string::npos) << "names the node that is short: " << r.err;
  EXPECT_NE(r.err.find(" of room in its memory cgroup for its 3 ranks"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(dir / "big.mkv"));
  // A job that fits: the render groups' line names the node with the least memory a rank.
  writeFile(dir / "small.xml", R"(<job kind="video"><dataset source="gen:taylor-green" resolution="32"/>
    <video width="32" height="32" fps="10" duration="0.2"/><keyframe/></job>)");
  const Outcome ok = run(cluster.mpirun("node1:1,node2:3", {program("worker/farm-render"), (dir / "small.xml").string(),
                                                           "-o", (dir / "small.mkv").string(), "--threads", "1"}));
  cluster.command({"set-node", "node2", "--memory", "none"});
  EXPECT_EQ(ok.exitCode, 0) << ok.err;
  EXPECT_NE(ok.out.find("; the least: node2: "), std::string::npos) << ok.out;
  fs::remove_all(dir);
}

// Each node checks its own /dev/shm: where node2's lacks the room, its ranks
// composite by messages (and its leader says so, naming it), node1's through
// shared memory, and the frame is still the one-rank frame.
TEST(FarmRenderAcrossNodes, ANodeWithoutRoomInDevShmCompositesByMessagesThere) {
  REQUIRE_CLUSTER();
  const fs::path dir = fs::temp_directory_path() / ("devshm-" + std::to_string(getpid()));
  fs::create_directories(dir);
  writeFile(dir / "job.xml", imageJob(R"(strategy="auto")"));
  cluster.command({"set-node", "node2", "--shm", "64K"});
  const Outcome r = run(cluster.mpirun("node1:2,node2:2", {program("worker/farm-render"), (dir / "job.xml").string(), "-o",
                                                          (dir / "nodes.png").string(), "--threads", "1"}));
  cluster.command({"set-node", "node2", "--shm", "256M"});
  ASSERT_EQ(r.exitCode, 0) << r.err;
  const std::string all = r.out + r.err;
  EXPECT_NE(all.find("compositing: /dev/shm on node2 has"), std::string::npos) << all;
  EXPECT_EQ(all.find("compositing: /dev/shm on node1"), std::string::npos) << all;
  const Outcome one = run({program("worker/farm-render"), (dir / "job.xml").string(), "-o", (dir / "one.png").string()});
  ASSERT_EQ(one.exitCode, 0) << one.err;
  EXPECT_LE(maxChannelDifference(farm::readPng((dir / "nodes.png").string()), farm::readPng((dir / "one.png").string())), 1);
  fs::remove_all(dir);
}

// The output's folder must be one every node sees, the same on each: one in
// this machine's /tmp (which no node sees), one in node1's own /tmp, and a
// folder of that name on both nodes (not shared) are refused with the nodes'
// names, before any frame; an output on shared storage is written.
TEST(FarmRenderAcrossNodes, AnOutputFolderANodeCannotSeeIsRefusedWithItsName) {
  REQUIRE_CLUSTER();
  const fs::path dir = fs::temp_directory_path() / ("output-" + std::to_string(getpid()));
  fs::create_directories(dir);
  writeFile(dir / "job.xml", imageJob(R"(strategy="auto")"));
  const auto render = [&](const std::string& out) {
    return run(cluster.mpirun("node1:1,node2:1", {program("worker/farm-render"), (dir / "job.xml").string(), "-o", out,
                                                  "--threads", "1"}));
  };
  const std::string headOnly = "/tmp/volfarm-head-only-" + std::to_string(getpid());
  fs::create_directories(headOnly);
  const Outcome head = render(headOnly + "/still.png");
  EXPECT_EQ(head.exitCode, 2);
  EXPECT_NE(head.err.find("farm-render: error: output " + headOnly + "/still.png: the folder " + headOnly +
                          " does not exist on node1 and node2: every node of a run must see the output's folder"),
            std::string::npos)
      << head.err;
  fs::remove_all(headOnly);
  const std::string nodeOwn = "/tmp/volfarm-node-own-" + std::to_string(getpid());
  cluster.command({"on", "node1", "mkdir", "-p", nodeOwn});
  const Outcome one = render(nodeOwn + "/still.png");
  EXPECT_EQ(one.exitCode, 2);
  EXPECT_NE(one.err.find("does not exist on node2 (node1 sees it)"), std::string::npos) << one.err;
  cluster.command({"on", "node2", "mkdir", "-p", nodeOwn});
  const Outcome two = render(nodeOwn + "/still.png");
  EXPECT_EQ(two.exitCode, 2);
  EXPECT_NE(two.err.find("node2 sees another folder " + nodeOwn + " than node1, where rank 0 writes the output"),
            std::string::npos)
      << two.err;
  for (const Outcome* r : {&head, &one, &two}) EXPECT_EQ(r->err.find("rank 0 failed"), std::string::npos) << r->err;
  const Outcome left = cluster.command({"on", "node1", "ls", "-A", nodeOwn});
  EXPECT_EQ(left.out, "") << "no probe or partial file left on node1";
  for (const char* node : {"node1", "node2"}) cluster.command({"on", node, "rm", "-rf", nodeOwn});
  const Outcome shared = render((dir / "still.png").string());
  EXPECT_EQ(shared.exitCode, 0) << shared.err;
  EXPECT_TRUE(fs::exists(dir / "still.png"));
  for (const auto& e : fs::directory_iterator(dir)) EXPECT_EQ(e.path().filename().string().rfind(".volfarm-probe", 0), std::string::npos);
  fs::remove_all(dir);
}
