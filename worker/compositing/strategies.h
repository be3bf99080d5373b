// The compositing strategies behind the table in compositor.h. Each one is a
// plan (its communication schedule, also used by the cost model) and a
// function of the common signature that executes that plan.
#pragma once

#include "worker/compositing/composite_plan.h"
#include "worker/compositing/compositor.h"

namespace worker {

// Binary swap; a non-power-of-two P first folds the back rank of each of the
// first P - 2^m depth-adjacent pairs into its front neighbour.
CompositePlan binarySwapPlan(int ranks, int width, int height);
void compositeBinarySwap(MPI_Comm, const farm::PartialImage&, const std::vector<int>&, const CompositeOptions&,
                         farm::PartialImage&, CompositeStats&);

// Radix-k with P factored into group sizes <= k (radixFactors).
CompositePlan radixKPlan(int ranks, int width, int height, int k);
void compositeRadixK(MPI_Comm, const farm::PartialImage&, const std::vector<int>&, const CompositeOptions&,
                     farm::PartialImage&, CompositeStats&);

// Direct send: one round, every rank owns a tile and receives it from all.
CompositePlan directSendPlan(int ranks, int width, int height);
void compositeDirectSend(MPI_Comm, const farm::PartialImage&, const std::vector<int>&, const CompositeOptions&,
                         farm::PartialImage&, CompositeStats&);

// One node, no messages: partials read in place from SharedImages
// (options.shared); each rank composites a tile of rows, the root copies the
// others' tiles. Throws std::invalid_argument without usable shared images.
void compositeSharedMemory(MPI_Comm, const farm::PartialImage&, const std::vector<int>&, const CompositeOptions&,
                           farm::PartialImage&, CompositeStats&);
// Whether options.shared is there and usable (the same on every rank).
bool sharedMemoryApplies(const CompositeOptions& options);

// Two levels across nodes (options.nodes): each node's ranks into an image at
// the node's leader (shared memory, or messages where /dev/shm has no room),
// then the leaders by messages. Where a node's ranks are not consecutive in
// `order`, all ranks at once by messages instead (stats say which ran).
void compositeAcrossNodes(MPI_Comm, const farm::PartialImage&, const std::vector<int>&, const CompositeOptions&,
                          farm::PartialImage&, CompositeStats&);
// Whether options.nodes spans nodes, one of them with more than one rank.
bool twoLevelsApply(const CompositeOptions& options);
// Whether every node's ranks are consecutive positions of `order`.
bool nodesAreLayersOf(const std::vector<int>& order, const NodeLayout& layout);

// The plan a message strategy runs ("auto": cheapestMessageStrategy's); throws
// std::invalid_argument for shared-memory, which sends none.
CompositePlan planFor(farm::Compositing strategy, int ranks, int width, int height, const CompositeOptions& options);

}  // namespace worker
