// What MPI calls a node, on the simulated nodes of deploy/slurm/local-cluster.sh
// (run by on_cluster.sh with a host list): ranks on different nodes see
// different processor names, MPI_COMM_TYPE_SHARED holds one node's ranks and
// no other, and every node has its own /tmp and /dev/shm. Arguments after the
// GoogleTest ones: --expect-nodes N.
// Only EXPECT (never ASSERT) before collectives, so no rank leaves early.
#include <gtest/gtest.h>
#include <mpi.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <set>
#include <string>
#include <vector>

#include "tests/worker/mpi_ranks.h"

namespace {

namespace fs = std::filesystem;

using farmtest::rankOf;
using farmtest::sizeOf;

int expectedNodes() {
  for (const std::string& a : ::testing::internal::GetArgvs())
    if (a.rfind("--expect-nodes=", 0) == 0) return std::stoi(a.substr(15));
  return 0;
}

constexpr int kNameBytes = MPI_MAX_PROCESSOR_NAME;

// Every rank's processor name, on every rank.
std::vector<std::string> processorNames(MPI_Comm comm) {
  char mine[kNameBytes] = {};
  int length = 0;
  MPI_Get_processor_name(mine, &length);
  std::vector<char> all(size_t(sizeOf(comm)) * kNameBytes);
  MPI_Allgather(mine, kNameBytes, MPI_CHAR, all.data(), kNameBytes, MPI_CHAR, comm);
  std::vector<std::string> names;
  for (int r = 0; r < sizeOf(comm); ++r) names.emplace_back(&all[size_t(r) * kNameBytes]);
  return names;
}

}  // namespace

TEST(NodeIdentity, RanksOnDifferentNodesSeeDifferentNames) {
  const std::vector<std::string> names = processorNames(MPI_COMM_WORLD);
  const std::set<std::string> distinct(names.begin(), names.end());
  const int expected = expectedNodes();
  EXPECT_GT(expected, 0) << "give --expect-nodes=N";
  EXPECT_EQ(int(distinct.size()), expected);
  // The names are the nodes' own hostnames, not this machine's.
  char host[256] = {};
  gethostname(host, sizeof host - 1);
  EXPECT_EQ(names[size_t(rankOf())], host);
  for (const std::string& n : distinct) EXPECT_EQ(n.rfind("node", 0), 0u) << n;
}

TEST(NodeIdentity, TheSharedSplitIsOneNodesRanks) {
  const std::vector<std::string> names = processorNames(MPI_COMM_WORLD);
  MPI_Comm node;
  MPI_Comm_split_type(MPI_COMM_WORLD, MPI_COMM_TYPE_SHARED, 0, MPI_INFO_NULL, &node);
  const std::vector<std::string> members = processorNames(node);
  const std::string& mine = names[size_t(rankOf())];
  // Exactly the ranks with this rank's name: none from another node, none missing.
  int sameName = 0;
  for (const std::string& n : names) sameName += n == mine;
  EXPECT_EQ(sizeOf(node), sameName);
  for (const std::string& n : members) EXPECT_EQ(n, mine);
  // A window shared within the node works there (the compositor's shared memory).
  double* base = nullptr;
  MPI_Win win;
  MPI_Win_allocate_shared(sizeof(double), sizeof(double), MPI_INFO_NULL, node, &base, &win);
  *base = rankOf();
  MPI_Win_fence(0, win);
  for (int r = 0; r < sizeOf(node); ++r) {
    MPI_Aint size = 0;
    int unit = 0;
    double* theirs = nullptr;
    MPI_Win_shared_query(win, r, &size, &unit, &theirs);
    EXPECT_EQ(names[size_t(*theirs)], mine);
  }
  MPI_Win_fence(0, win);
  MPI_Win_free(&win);
  MPI_Comm_free(&node);
}

TEST(NodeIdentity, EveryNodeHasItsOwnTmpAndDevShm) {
  const std::vector<std::string> names = processorNames(MPI_COMM_WORLD);
  long run = getpid();  // rank 0's: a name of this run's own, the same on every rank
  MPI_Bcast(&run, 1, MPI_LONG, 0, MPI_COMM_WORLD);
  const std::string tag = "volfarm-node-identity-" + std::to_string(run) + "-";
  for (const char* dir : {"/tmp", "/dev/shm"}) {
    const fs::path mine = fs::path(dir) / (tag + std::to_string(rankOf()));
    std::ofstream(mine) << names[size_t(rankOf())];
    MPI_Barrier(MPI_COMM_WORLD);
    for (int r = 0; r < sizeOf(); ++r) {
      const bool sameNode = names[size_t(r)] == names[size_t(rankOf())];
      EXPECT_EQ(fs::exists(fs::path(dir) / (tag + std::to_string(r))), sameNode) << dir << ": rank " << r;
    }
    MPI_Barrier(MPI_COMM_WORLD);
    fs::remove(mine);
  }
}
