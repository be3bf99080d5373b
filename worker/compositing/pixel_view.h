// A view of premultiplied pixels covering a rectangle of the frame, rows
// `stride` pixels apart: a PartialImage, a sub-rectangle of one, a receive
// buffer or the final frame, without copying any of them.
#pragma once

#include <cstddef>

#include "farm/image/image.h"

namespace worker {

template <class Pixel>
struct BasicPixelView {
  farm::Rect2i rect;
  Pixel* data = nullptr;  // pixel (rect.x0, rect.y0)
  size_t stride = 0;      // pixels from one row to the next

  Pixel* row(int y) const { return data + size_t(y - rect.y0) * stride; }  // pixel (rect.x0, y)
  Pixel* at(int x, int y) const { return row(y) + (x - rect.x0); }
  // Rows are back to back: the view is one block of memory.
  bool contiguous() const { return rect.empty() || rect.height() == 1 || stride == size_t(rect.width()); }
  // The part inside `r`, same memory.
  BasicPixelView sub(const farm::Rect2i& r) const {
    const farm::Rect2i s = rect.intersect(r);
    if (s.empty()) return {{}, data, stride};
    return {s, at(s.x0, s.y0), stride};
  }
};

using PixelView = BasicPixelView<const farm::RGBA>;
using MutablePixelView = BasicPixelView<farm::RGBA>;

inline PixelView viewOf(const farm::PartialImage& img) {
  return {img.rect(), img.pixels().data(), size_t(img.rect().width())};
}
inline MutablePixelView viewOf(farm::PartialImage& img) {
  return {img.rect(), img.pixels().data(), size_t(img.rect().width())};
}

}  // namespace worker
