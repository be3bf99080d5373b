// One frame cut into stripes of rows across the ranks of a communicator whose
// ranks each hold the whole volume (render groups of one rank): each rank
// renders its stripes (FrameRequest::only) and rank 0 gathers them into the
// frame. A ray's result does not depend on the rays marched beside it, so
// every pixel is the one-rank pixel and the frame is the one-rank frame bit
// for bit, at any rank count (docs/compositing.md, "Render groups").
// Stripes of 16 rows taken in turn spread the volume's middle, where the work
// is, over every rank.
#pragma once

#include <mpi.h>

#include <vector>

#include "farm/core/bounds.h"
#include "farm/image/image.h"

namespace worker {

constexpr int kStripeRows = 16;

// The stripes of `rank` among `ranks` in a width x height frame: rows
// [rows * i, rows * (i + 1)) for every i with i mod ranks = rank, top first.
std::vector<farm::Rect2i> stripesOf(int rank, int ranks, int width, int height, int rows = kStripeRows);

// Collective over `comm`: every rank hands in its render of its own stripes
// (stripesOf with its rank; pixels elsewhere are not read); rank 0 gets the
// whole frame, premultiplied, transparent where no stripe reached; the other
// ranks an empty image.
farm::PartialImage gatherStripes(MPI_Comm comm, const farm::PartialImage& mine, int rows = kStripeRows);

}  // namespace worker
