// The "over" of a region's pieces, front to back, into a view of the frame:
// the one inner pass every strategy runs (plan_executor.cpp, shared_memory.cpp).
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "farm/image/image.h"
#include "worker/compositing/pixel_view.h"
#include "worker/compositing/scratch.h"

namespace worker {

// One piece of the region being composited, at its depth position: float32
// pixels, or float16 pixels that are decoded one row at a time.
struct Source {
  int position = 0;
  farm::Rect2i rect;
  const farm::RGBA* f32 = nullptr;
  const uint16_t* f16 = nullptr;
  size_t stride = 0;  // pixels
};

// Every pixel of `out`: the sources composited front to back (position order),
// transparent where none covers it. Row by row, so a row stays in cache while
// its sources are laid over it. Each row tracks the span [begin, end) its
// sources have filled so far: "over" runs only where a source meets that span;
// where it meets nothing it is copied (over a transparent pixel is the pixel
// itself), and only pixels no source covers are cleared. `rowScratch` holds
// one decoded float16 row.
void compositeRows(std::vector<Source>& sources, const MutablePixelView& out, Scratch& rowScratch);

}  // namespace worker
