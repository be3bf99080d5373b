// Compositing across nodes in two levels ("auto" where a group spans nodes):
// first the ranks of each node, through the memory they share (or by
// messages where the node's /dev/shm has no room), into one image at the
// node's leader; then the leaders, by the message strategy the cost model
// picks for the node count. A node's ranks must be consecutive in the
// visibility order for their image to be one layer: so it is when their boxes
// form a subtree of the k-d split (SplitOptions::leafBlocks). Where they are
// not (an order of the caller's own), all ranks composite at once by messages.
#include <algorithm>
#include <stdexcept>
#include <string>

#include "worker/compositing/node_layout.h"
#include "worker/compositing/plan_executor.h"
#include "worker/compositing/shared_images.h"
#include "worker/compositing/strategies.h"

namespace worker {

using farm::PartialImage;

namespace {

// The message strategies' options: no shared memory, no nodes.
CompositeOptions messagesOnly(const CompositeOptions& options) {
  CompositeOptions m = options;
  m.shared = nullptr;
  m.nodes = nullptr;
  return m;
}

void add(CompositeStats& sum, const CompositeStats& part) {
  sum.bytesSent += part.bytesSent;
  sum.messagesSent += part.messagesSent;
  sum.bytesReceived += part.bytesReceived;
  sum.rounds += part.rounds;
  sum.packSeconds += part.packSeconds;
  sum.waitSeconds += part.waitSeconds;
  sum.transferSeconds += part.transferSeconds;
  sum.compositeSeconds += part.compositeSeconds;
  sum.gatherSeconds += part.gatherSeconds;
}

// The image a node's leader composites its ranks into, kept from call to call.
PartialImage& nodeImage() {
  thread_local PartialImage image;
  return image;
}

}  // namespace

bool nodesAreLayersOf(const std::vector<int>& order, const NodeLayout& layout) {
  const std::vector<int> position = positionsOf(order, layout.ranks());
  for (int n = 0; n < layout.nodes(); ++n) {
    int lo = layout.ranks(), hi = -1;
    for (int r : layout.ranksOn(n)) lo = std::min(lo, position[size_t(r)]), hi = std::max(hi, position[size_t(r)]);
    if (hi - lo + 1 != int(layout.ranksOn(n).size())) return false;
  }
  return true;
}

bool twoLevelsApply(const CompositeOptions& options) {
  if (!options.nodes || !options.nodes->spansNodes()) return false;
  for (int n = 0; n < options.nodes->nodes(); ++n)
    if (options.nodes->ranksOn(n).size() > 1) return true;
  return false;  // one rank per node: one level of messages is all there is
}

void compositeAcrossNodes(MPI_Comm comm, const PartialImage& local, const std::vector<int>& order,
                          const CompositeOptions& options, PartialImage& frame, CompositeStats& stats) {
  const double start = MPI_Wtime();
  if (!options.nodes) throw std::invalid_argument("compositing across nodes needs the group's NodeLayout");
  const NodeLayout& layout = *options.nodes;
  int ranks = 1;
  MPI_Comm_size(comm, &ranks);
  if (layout.ranks() != ranks) throw std::invalid_argument("compositing: CompositeOptions::nodes belongs to another communicator");
  const int width = local.width(), height = local.height();
  const CompositeOptions messages = messagesOnly(options);
  if (!nodesAreLayersOf(order, layout)) {
    // Some node's ranks are not one layer of depth: all ranks at once.
    cheapestMessageStrategy(ranks, width, height, messages).function(comm, local, order, messages, frame, stats);
    return;
  }
  const std::vector<int> position = positionsOf(order, ranks);
  const auto byPosition = [&](int a, int b) { return position[size_t(a)] < position[size_t(b)]; };
  stats = {};
  stats.strategy = "two-level";

  // Within the node: its ranks front to back, as ranks of the node's communicator.
  const std::vector<int>& members = layout.ranksOn(layout.myNode());
  const PartialImage* layer = &local;
  if (members.size() > 1) {
    std::vector<int> sorted = members;
    std::sort(sorted.begin(), sorted.end(), byPosition);
    std::vector<int> nodeOrder;
    for (int r : sorted) nodeOrder.push_back(int(std::find(members.begin(), members.end(), r) - members.begin()));
    CompositeOptions within = messages;
    SharedImages* shared = layout.shared();
    // Collective over the node: a /dev/shm without room sends messages there.
    const bool inShared = shared && shared->usable() && shared->reserve(width, height);
    if (inShared) within.shared = shared;
    const CompositeStrategy& withinNode = inShared ? compositeStrategy(farm::Compositing::SharedMemory)
                                                   : cheapestMessageStrategy(int(members.size()), width, height, messages);
    stats.withinNode = withinNode.name();
    PartialImage& image = nodeImage();
    const bool leader = layout.isLeader();
    if (leader && within.shared)  // the node's image stays where its ranks composited it
      image = PartialImage::borrowing(width, height, {0, 0, width, height}, shared->frameMemory(width, height));
    else if (leader && image.borrowsPixels())
      image = PartialImage();
    CompositeStats part;
    withinNode.function(layout.nodeComm(), local, nodeOrder, within, image, part);
    add(stats, part);
    layer = &image;
  }

  // Between the nodes: the leaders, nodes front to back.
  const CompositeStrategy& betweenNodes = cheapestMessageStrategy(layout.nodes(), width, height, messages);
  stats.betweenNodes = betweenNodes.name();
  if (layout.isLeader()) {
    std::vector<int> nodes(size_t(layout.nodes()));
    for (int n = 0; n < layout.nodes(); ++n) nodes[size_t(n)] = n;
    std::vector<int> first(size_t(layout.nodes()), ranks);
    for (int r = 0; r < ranks; ++r)
      first[size_t(layout.nodeOf(r))] = std::min(first[size_t(layout.nodeOf(r))], position[size_t(r)]);
    std::sort(nodes.begin(), nodes.end(), [&](int a, int b) { return first[size_t(a)] < first[size_t(b)]; });
    CompositeStats part;
    betweenNodes.function(layout.leaders(), *layer, nodes, messages, frame, part);
    add(stats, part);
  }
  stats.seconds = MPI_Wtime() - start;
}

}  // namespace worker
