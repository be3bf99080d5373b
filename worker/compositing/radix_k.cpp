// Radix-k (Peterka et al. 2009): P = k_1 * k_2 * ... with every k_i <= k;
// round i composites within groups of k_i ranks, each member keeping 1/k_i of
// the group's region. k = 2 is binary swap without fold-in for powers of two;
// a prime P > k is one direct-send round. No rank ever idles.
#include "worker/compositing/plan_executor.h"
#include "worker/compositing/strategies.h"

namespace worker {

CompositePlan radixKPlan(int ranks, int width, int height, int k) {
  return CompositePlan("radix-k", ranks, width, height, radixFactors(ranks, k), 0);
}

void compositeRadixK(MPI_Comm comm, const farm::PartialImage& local, const std::vector<int>& order,
                     const CompositeOptions& options, farm::PartialImage& frame, CompositeStats& stats) {
  int ranks = 1;
  MPI_Comm_size(comm, &ranks);
  executePlan(radixKPlan(ranks, local.width(), local.height(), options.radixK), comm, local, order, options, frame,
              stats);
}

}  // namespace worker
