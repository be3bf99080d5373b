// Binary swap (Ma et al. 1994) for any rank count. Non-powers of two use a
// fold-in round: with P = 2^m + r, the back rank of each of the first r
// depth-adjacent pairs sends its whole (occupied) image to the front one, so
// the 2^m survivors are still depth-contiguous. Costs one extra round and up to
// one full image per folded pair; 2-3 swap avoids that, radix-k too.
#include "worker/compositing/plan_executor.h"
#include "worker/compositing/strategies.h"

namespace worker {

CompositePlan binarySwapPlan(int ranks, int width, int height) {
  int survivors = 1;
  while (survivors * 2 <= ranks) survivors *= 2;
  std::vector<int> factors;
  for (int s = survivors; s > 1; s /= 2) factors.push_back(2);
  return CompositePlan("binary-swap", ranks, width, height, factors, ranks - survivors);
}

void compositeBinarySwap(MPI_Comm comm, const farm::PartialImage& local, const std::vector<int>& order,
                         const CompositeOptions& options, farm::PartialImage& frame, CompositeStats& stats) {
  int ranks = 1;
  MPI_Comm_size(comm, &ranks);
  executePlan(binarySwapPlan(ranks, local.width(), local.height()), comm, local, order, options, frame, stats);
}

}  // namespace worker
