// Images in memory that every rank of a node maps (an MPI-3 shared window):
// each rank's partial image, which the renderer writes there, and the root's
// frame, into which every rank composites its tile of rows. The
// "shared-memory" strategy reads the partials in place, so compositing on one
// node sends no pixels and copies none: a frame that borrows frameMemory()
// is complete when the call returns (docs/compositing.md, "Shared memory").
//
// Each rank's part of the window is its own pages ("alloc_shared_noncontig"),
// first written by that rank: a 64-byte header (the partial's rect), room for
// a partial as large as the frame, and at rank 0 room for the frame.
#pragma once

#include <mpi.h>

#include <cstddef>
#include <cstdint>
#include <vector>

#include "farm/image/image.h"

namespace worker {

class SharedImages {
 public:
  // Collective over `comm`. Allocates nothing yet; usable() is false unless
  // every rank of `comm` is on this node (the same answer on every rank).
  explicit SharedImages(MPI_Comm comm);
  ~SharedImages();  // collective: frees the window
  SharedImages(const SharedImages&) = delete;
  SharedImages& operator=(const SharedImages&) = delete;

  bool usable() const { return usable_; }
  // A duplicate of the communicator it was made for (same ranks, same order).
  MPI_Comm comm() const { return comm_; }
  int ranks() const { return ranks_; }

  // Collective, with the same size on every rank: room for width x height
  // frames. Grows only; growing frees the old window, so memory handed out
  // before (partialMemory) must no longer be in use. Where the file system
  // behind the window (tmpfs, /dev/shm; a container's may hold 64 MB) lacks
  // the room, it allocates nothing and is no longer usable (the same on every
  // rank; a warning says why): "auto" then sends messages. Returns usable().
  bool reserve(int width, int height);
  // Collective (it may grow): this rank's partial-image memory for a frame of
  // that size, or none when not usable. Render into it, then composite with
  // the "shared-memory" strategy.
  farm::PixelMemory partialMemory(int width, int height);
  // On rank 0, after reserve (or partialMemory) for this size: memory for the
  // frame that ranks composite into directly (PartialImage::borrowing). It is
  // rewritten by the next composite (use the frame before that, or copy it)
  // and gone once reserve grows the window.
  farm::PixelMemory frameMemory(int width, int height) const;

  // The rows of the frame rank `rank` composites: [h r / P, h (r + 1) / P).
  farm::Rect2i tileOf(int rank, int width, int height) const;

  struct Part {
    int32_t* header = nullptr;  // x0, y0, x1, y1 of the partial's rect
    farm::RGBA* partial = nullptr;
    farm::RGBA* frame = nullptr;  // rank 0's part only
  };
  // Rank `rank`'s part, as this process maps it.
  Part part(int rank) const { return parts_.at(size_t(rank)); }
  size_t capacity() const { return pixels_; }  // of a partial and of the frame, in pixels

  // What every rank wrote here before the call is seen by every rank after it
  // (MPI_Win_sync, barrier, MPI_Win_sync: the unified memory model). `sleepy`
  // as in mpi_waiting.h.
  void synchronize(bool sleepy);

 private:
  void release();

  MPI_Comm comm_ = MPI_COMM_NULL;
  int ranks_ = 1, rank_ = 0;
  bool usable_ = false;
  MPI_Win window_ = MPI_WIN_NULL;
  size_t pixels_ = 0;
  std::vector<Part> parts_;
};

}  // namespace worker
