// Compositing on one node through shared memory: every rank's partial lies
// in a window all ranks map (SharedImages), so rank r lays the partials over
// one another, front to back, straight from where they were rendered, for its
// tile of rows, into the root's frame in the window. No pixel is sent. A
// partial rendered elsewhere is first copied into the window by its own rank
// (on its own core, all ranks at once); a root frame outside the window gets
// the other ranks' tiles copied from there.
#include <cstring>
#include <stdexcept>
#include <string>

#include "worker/compositing/composite_rows.h"
#include "worker/compositing/mpi_waiting.h"
#include "worker/compositing/pixel_view.h"
#include "worker/compositing/plan_executor.h"
#include "worker/compositing/shared_images.h"
#include "worker/compositing/strategies.h"

namespace worker {

using farm::PartialImage;
using farm::Rect2i;
using farm::RGBA;

namespace {

Rect2i headerRect(const SharedImages::Part& part) {
  return {part.header[0], part.header[1], part.header[2], part.header[3]};
}

SharedImages& sharedImagesFor(MPI_Comm comm, const CompositeOptions& options) {
  if (!sharedMemoryApplies(options))
    throw std::invalid_argument(
        "compositing: the shared-memory strategy needs every rank on one node and their SharedImages "
        "(CompositeOptions::shared)");
  int same = MPI_UNEQUAL;
  MPI_Comm_compare(comm, options.shared->comm(), &same);
  if (same != MPI_IDENT && same != MPI_CONGRUENT)
    throw std::invalid_argument("compositing: CompositeOptions::shared belongs to another communicator");
  return *options.shared;
}

Scratch& decodedRow() {
  thread_local Scratch row;
  return row;
}

}  // namespace

bool sharedMemoryApplies(const CompositeOptions& options) { return options.shared && options.shared->usable(); }

void compositeSharedMemory(MPI_Comm comm, const PartialImage& local, const std::vector<int>& order,
                           const CompositeOptions& options, PartialImage& frame, CompositeStats& stats) {
  const double start = MPI_Wtime();
  SharedImages& shared = sharedImagesFor(comm, options);
  const int ranks = shared.ranks();
  int me = 0;
  MPI_Comm_rank(comm, &me);
  const std::vector<int> position = positionsOf(order, ranks);
  const int width = local.width(), height = local.height();
  stats = {};
  stats.strategy = "shared-memory";
  stats.rounds = 1;
  const bool sleepy = options.waitAsleep || ranksOutnumberCores(comm);
  if (!shared.reserve(width, height))  // collective; every rank has the frame's size
    throw std::runtime_error("compositing: no room for the shared images of a " + std::to_string(width) + "x" +
                             std::to_string(height) + " frame (see the warning)");

  const SharedImages::Part mine = shared.part(me);
  {
    const Timed packing(stats.packSeconds);
    const farm::PixelSpan<const RGBA> px = local.pixels();
    if (px.size() > shared.capacity())
      throw std::invalid_argument("compositing: partial image is larger than its frame");
    if (!px.empty() && px.data() != mine.partial) std::memcpy(mine.partial, px.data(), px.size() * sizeof(RGBA));
    const Rect2i r = local.rect();
    mine.header[0] = r.x0;
    mine.header[1] = r.y0;
    mine.header[2] = r.x1;
    mine.header[3] = r.y1;
  }
  {
    const Timed waiting(stats.waitSeconds);
    shared.synchronize(sleepy);  // every partial and its rect are in place
  }

  const Rect2i full{0, 0, width, height};
  if (me == 0) reuseOrMakeFullFrame(frame, width, height);
  const Rect2i tile = shared.tileOf(me, width, height);
  RGBA* const sharedFrame = shared.part(0).frame;  // where the other ranks write their tiles
  {
    const Timed compositing(stats.compositeSeconds);
    std::vector<Source> sources;
    for (int r = 0; r < ranks; ++r) {
      const Rect2i rect = headerRect(shared.part(r));
      if (rect.intersect(tile).empty()) continue;
      if (!(rect.intersect(full) == rect) || size_t(rect.area()) > shared.capacity())
        throw std::runtime_error("compositing: rank " + std::to_string(r) + " left a partial rect outside the frame");
      sources.push_back({position[size_t(r)], rect, shared.part(r).partial, nullptr, size_t(rect.width())});
    }
    const MutablePixelView target =
        me == 0 ? viewOf(frame).sub(tile)
                : MutablePixelView{tile, sharedFrame + size_t(tile.y0) * size_t(width), size_t(width)};
    if (!tile.empty()) compositeRows(sources, target, decodedRow());
  }
  {
    const Timed waiting(stats.waitSeconds);
    shared.synchronize(sleepy);  // every tile is composited; the partials may be reused
  }
  const double gatherStart = MPI_Wtime();
  if (me == 0 && frame.pixels().data() != sharedFrame) {
    // A frame of the caller's own: the other tiles are copied in.
    const Timed copying(stats.transferSeconds);
    const size_t rows = size_t(height - shared.tileOf(1, width, height).y0);
    const size_t first = size_t(width) * size_t(height) - rows * size_t(width);
    std::memcpy(frame.pixels().data() + first, sharedFrame + first, rows * size_t(width) * sizeof(RGBA));
  }
  const double end = MPI_Wtime();
  stats.gatherSeconds = end - gatherStart;
  stats.seconds = end - start;
}

}  // namespace worker
