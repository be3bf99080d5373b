// Runs a CompositePlan over MPI: for each round, post the receives, send the
// occupied part of each outgoing piece, composite the pieces of the kept
// region in position (= depth) order; finally gather to rank 0, whose own
// region and received pixels go straight into `frame`.
//
// No per-call allocation in steady state: received pixels, packed pieces and
// the images held between rounds live in buffers kept by the calling thread
// (as large as the largest frame composited on it), and `frame` is reused
// when it already has the frame's size.
#pragma once

#include "worker/compositing/composite_plan.h"
#include "worker/compositing/compositor.h"

namespace worker {

// On rank 0 of `comm`, `frame` becomes the full composited frame; elsewhere it is untouched.
void executePlan(const CompositePlan& plan, MPI_Comm comm, const farm::PartialImage& local,
                 const std::vector<int>& order, const CompositeOptions& options, farm::PartialImage& frame,
                 CompositeStats& stats);

// Makes `frame` the full width x height frame, keeping its pixels when it
// already is one (a caller that keeps it pays no allocation per frame).
void reuseOrMakeFullFrame(farm::PartialImage& frame, int width, int height);

// Throws std::invalid_argument unless `order` is a permutation of 0..ranks-1.
// Returns the inverse: position of each rank.
std::vector<int> positionsOf(const std::vector<int>& order, int ranks);

}  // namespace worker
