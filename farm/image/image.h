// Premultiplied RGBA float images. A PartialImage covers only a rectangle of
// the full frame (the screen footprint of a subvolume); everything outside it
// is transparent. "Over" is the only blend; the background is applied once,
// after the final composite (docs/design.md, "Partial images").
#pragma once

#include <cstdint>
#include <vector>

#include "farm/core/bounds.h"
#include "farm/core/vec.h"

namespace farm {

struct RGBA {
  float r = 0, g = 0, b = 0, a = 0;  // premultiplied: r, g, b <= a
};

// front over back, premultiplied.
inline RGBA over(const RGBA& front, const RGBA& back) {
  const float t = 1.0f - front.a;
  return {front.r + t * back.r, front.g + t * back.g, front.b + t * back.b, front.a + t * back.a};
}

class PartialImage {
 public:
  PartialImage() = default;
  // A transparent image of frame size width x height covering `rect`.
  PartialImage(int width, int height, Rect2i rect);
  static PartialImage full(int width, int height) { return PartialImage(width, height, {0, 0, width, height}); }

  int width() const { return width_; }    // of the whole frame
  int height() const { return height_; }  // of the whole frame
  const Rect2i& rect() const { return rect_; }

  RGBA& at(int x, int y) { return pixels_[index(x, y)]; }
  const RGBA& at(int x, int y) const { return pixels_[index(x, y)]; }
  // Any pixel of the frame; transparent outside rect().
  RGBA get(int x, int y) const;

  std::vector<RGBA>& pixels() { return pixels_; }
  const std::vector<RGBA>& pixels() const { return pixels_; }

  // this = this over back (this is in front), over the union of the rects.
  void compositeOver(const PartialImage& back);
  // A copy restricted (or extended, with transparent pixels) to `r`.
  PartialImage cropped(Rect2i r) const;
  // Smallest rect holding every pixel with alpha > 0 (empty if none).
  Rect2i occupiedRect() const;

 private:
  size_t index(int x, int y) const { return size_t(y - rect_.y0) * rect_.width() + (x - rect_.x0); }
  int width_ = 0, height_ = 0;
  Rect2i rect_;
  std::vector<RGBA> pixels_;
};

// 8-bit RGB frame after the background is applied (straight colour).
struct ImageRGB8 {
  int width = 0, height = 0;
  std::vector<uint8_t> rgb;  // row-major, top row first
};

// final = C + (1 - A) * background, quantised with rounding.
ImageRGB8 toRGB8(const PartialImage& img, Color background);

// Largest absolute per-channel difference between two frames (over the whole frame).
float maxAbsDifference(const PartialImage& a, const PartialImage& b);

}  // namespace farm
