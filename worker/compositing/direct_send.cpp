// Direct send (Hsu 1993; IceT "direct"): every rank owns one tile of a grid of
// P tiles and receives that tile's part of every other partial in one round,
// composites them in visibility order, then the tiles are gathered. One round,
// but P - 1 messages per rank: latency-bound for large P.
#include "worker/compositing/plan_executor.h"
#include "worker/compositing/strategies.h"

namespace worker {

CompositePlan directSendPlan(int ranks, int width, int height) {
  std::vector<int> factors;
  if (ranks > 1) factors.push_back(ranks);
  return CompositePlan("direct-send", ranks, width, height, factors, 0);
}

void compositeDirectSend(MPI_Comm comm, const farm::PartialImage& local, const std::vector<int>& order,
                         const CompositeOptions& options, farm::PartialImage& frame, CompositeStats& stats) {
  int ranks = 1;
  MPI_Comm_size(comm, &ranks);
  executePlan(directSendPlan(ranks, local.width(), local.height()), comm, local, order, options, frame, stats);
}

}  // namespace worker
