// Painting onto a finished frame (premultiplied RGBA, the whole frame):
// "over" with a colour and a coverage, and a count of the pixels painted.
#pragma once

#include <cstdint>
#include <vector>

#include "farm/core/bounds.h"
#include "farm/image/image.h"
#include "farm/overlay/font.h"

namespace farm {

class OverlayCanvas {
 public:
  // `frame` must cover the whole frame (rect() = 0, 0, width, height).
  explicit OverlayCanvas(PartialImage& frame);

  int width() const { return w_; }
  int height() const { return h_; }

  // Colour c with coverage a over pixel (x, y); outside the frame nothing.
  void blend(int x, int y, Color c, float a);
  void fill(const Rect2i& r, Color c, float a);
  // Text coverage with its top left at (x, y).
  void text(const TextBitmap& b, int x, int y, Color c, float a);
  // Pixels painted so far (each once, however often it was painted).
  uint64_t painted() const { return painted_; }

 private:
  PartialImage& frame_;
  int w_, h_;
  std::vector<uint8_t> touched_;
  uint64_t painted_ = 0;
};

}  // namespace farm
