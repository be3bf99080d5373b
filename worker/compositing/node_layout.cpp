#include "worker/compositing/node_layout.h"

#include <algorithm>

#include "worker/compositing/mpi_waiting.h"

namespace worker {

NodeLayout::NodeLayout(MPI_Comm comm) {
  int size = 1;
  MPI_Comm_size(comm, &size);
  MPI_Comm_rank(comm, &rank_);
  checkMpi(MPI_Comm_split_type(comm, MPI_COMM_TYPE_SHARED, 0, MPI_INFO_NULL, &node_), "MPI_Comm_split_type");
  int nodeRank = 0;
  MPI_Comm_rank(node_, &nodeRank);
  // Every rank's node leader (the node's rank 0 keeps comm's order) and
  // processor name, in one exchange: collectives across nodes cost.
  struct Rank {
    int leader;
    char name[MPI_MAX_PROCESSOR_NAME];
  } mine{};
  mine.leader = rank_;
  MPI_Bcast(&mine.leader, 1, MPI_INT, 0, node_);
  int length = 0;
  MPI_Get_processor_name(mine.name, &length);
  std::vector<Rank> all(static_cast<size_t>(size));
  MPI_Allgather(&mine, sizeof mine, MPI_BYTE, all.data(), sizeof mine, MPI_BYTE, comm);
  std::vector<int> leaderOf;
  for (const Rank& r : all) leaderOf.push_back(r.leader);
  // Nodes in the order of their leaders.
  std::vector<int> leaders = leaderOf;
  std::sort(leaders.begin(), leaders.end());
  leaders.erase(std::unique(leaders.begin(), leaders.end()), leaders.end());
  nodeOf_.resize(size_t(size));
  members_.assign(leaders.size(), {});
  for (int r = 0; r < size; ++r) {
    const int n = int(std::lower_bound(leaders.begin(), leaders.end(), leaderOf[size_t(r)]) - leaders.begin());
    nodeOf_[size_t(r)] = n;
    members_[size_t(n)].push_back(r);
  }
  for (int l : leaders) names_.emplace_back(all[size_t(l)].name);
  checkMpi(MPI_Comm_split(comm, nodeRank == 0 ? 0 : MPI_UNDEFINED, rank_, &leaders_), "MPI_Comm_split");
  if (members_[size_t(myNode())].size() > 1) shared_ = std::make_unique<SharedImages>(node_);  // collective on the node
}

NodeLayout::~NodeLayout() {
  int finalized = 0;
  MPI_Finalized(&finalized);
  if (finalized) return;
  shared_.reset();
  if (leaders_ != MPI_COMM_NULL) MPI_Comm_free(&leaders_);
  MPI_Comm_free(&node_);
}

bool NodeLayout::nodesAreBlocks() const {
  for (const std::vector<int>& m : members_)
    if (m.back() - m.front() + 1 != int(m.size())) return false;
  return true;
}

std::vector<int> NodeLayout::nodeSizes() const {
  std::vector<int> sizes;
  for (const std::vector<int>& m : members_) sizes.push_back(int(m.size()));
  return sizes;
}

MPI_Comm NodeLayout::groupedByNode(MPI_Comm comm) {
  int rank = 0;
  MPI_Comm_rank(comm, &rank);
  int key = 0;
  {
    const NodeLayout layout(comm);
    // Node by node (node 0 holds rank 0), each node's ranks in their order.
    for (int n = 0; n < layout.myNode(); ++n) key += int(layout.ranksOn(n).size());
    const std::vector<int>& mine = layout.ranksOn(layout.myNode());
    key += int(std::find(mine.begin(), mine.end(), rank) - mine.begin());
  }
  MPI_Comm grouped;
  checkMpi(MPI_Comm_split(comm, 0, key, &grouped), "MPI_Comm_split");
  return grouped;
}

}  // namespace worker
