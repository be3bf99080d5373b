// Which node each rank of a communicator is on, as MPI sees it
// (MPI_COMM_TYPE_SHARED), and what compositing across nodes needs of it: the
// ranks of this rank's node, the lowest rank of every node, the memory the
// node's ranks share (docs/compositing.md, "Across nodes").
//
// Nodes are numbered by their lowest rank (node 0 holds rank 0), so the
// leaders' communicator has rank n = the leader of node n.
#pragma once

#include <mpi.h>

#include <memory>
#include <string>
#include <vector>

#include "worker/compositing/shared_images.h"

namespace worker {

class NodeLayout {
 public:
  // Collective over `comm`.
  explicit NodeLayout(MPI_Comm comm);
  ~NodeLayout();  // collective: frees the communicators and the shared window
  NodeLayout(const NodeLayout&) = delete;
  NodeLayout& operator=(const NodeLayout&) = delete;

  int ranks() const { return int(nodeOf_.size()); }
  int nodes() const { return int(names_.size()); }
  bool spansNodes() const { return nodes() > 1; }
  int nodeOf(int rank) const { return nodeOf_.at(size_t(rank)); }
  const std::vector<int>& nodeOfRank() const { return nodeOf_; }
  int myNode() const { return nodeOf(rank_); }
  // The processor name of a node (its hostname), for messages.
  const std::string& nodeName(int node) const { return names_.at(size_t(node)); }
  // Ranks of `comm` on each node, ascending.
  const std::vector<int>& ranksOn(int node) const { return members_.at(size_t(node)); }
  // Whether each node's ranks are consecutive ranks of `comm`.
  bool nodesAreBlocks() const;
  // Ranks per node, in node order.
  std::vector<int> nodeSizes() const;

  // This node's ranks of `comm`, in its order (rank 0 there: the node's leader).
  MPI_Comm nodeComm() const { return node_; }
  // The leader of every node, in node order; MPI_COMM_NULL on other ranks.
  MPI_Comm leaders() const { return leaders_; }
  bool isLeader() const { return leaders_ != MPI_COMM_NULL; }
  // Memory this node's ranks share (made for nodeComm()); nullptr on a node of one rank.
  SharedImages* shared() const { return shared_.get(); }

  // A communicator of the same ranks, each node's ranks consecutive (in their
  // order in `comm`) and rank 0 kept: where a node's ranks are not a block of
  // `comm` already. Collective; the caller frees it.
  static MPI_Comm groupedByNode(MPI_Comm comm);

 private:
  int rank_ = 0;
  std::vector<int> nodeOf_;
  std::vector<std::string> names_;
  std::vector<std::vector<int>> members_;
  MPI_Comm node_ = MPI_COMM_NULL, leaders_ = MPI_COMM_NULL;
  std::unique_ptr<SharedImages> shared_;
};

}  // namespace worker
