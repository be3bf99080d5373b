// Runs a CompositePlan over MPI: for each round, post the receives, send the
// occupied part of each outgoing piece, wait, then composite the pieces of the
// kept region in position (= depth) order; finally gather to rank 0.
#pragma once

#include "worker/compositing/composite_plan.h"
#include "worker/compositing/compositor.h"

namespace worker {

farm::PartialImage executePlan(const CompositePlan& plan, MPI_Comm comm, const farm::PartialImage& local,
                               const std::vector<int>& order, const CompositeOptions& options, CompositeStats& stats);

// Throws std::invalid_argument unless `order` is a permutation of 0..ranks-1.
// Returns the inverse: position of each rank.
std::vector<int> positionsOf(const std::vector<int>& order, int ranks);

}  // namespace worker
