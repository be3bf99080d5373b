// Premultiplied RGBA float images. A PartialImage covers only a rectangle of
// the full frame (the screen footprint of a subvolume); everything outside it
// is transparent. "Over" is the only blend; the background is applied once,
// after the final composite (docs/design.md, "Partial images").
#pragma once

#include <cstddef>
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

// Memory a PartialImage may borrow for its pixels instead of owning them:
// memory the processes of a node share, where a compositor reads a partial
// image in place instead of copying it (worker/compositing/shared_images.h).
// Its owner keeps it alive, and lets nothing else write it, while an image uses it.
struct PixelMemory {
  RGBA* data = nullptr;
  size_t capacity = 0;  // pixels
};

// Pixels of an image, row-major over its rect: a pointer and a count.
template <class Pixel>
class PixelSpan {
 public:
  PixelSpan(Pixel* data, size_t size) : data_(data), size_(size) {}
  Pixel* data() const { return data_; }
  size_t size() const { return size_; }
  bool empty() const { return size_ == 0; }
  Pixel* begin() const { return data_; }
  Pixel* end() const { return data_ + size_; }
  Pixel& operator[](size_t i) const { return data_[i]; }

 private:
  Pixel* data_;
  size_t size_;
};

class PartialImage {
 public:
  PartialImage() = default;
  // A transparent image of frame size width x height covering `rect`.
  PartialImage(int width, int height, Rect2i rect);
  // The same in `memory` when it holds the rect's pixels (else in memory of its own).
  PartialImage(int width, int height, Rect2i rect, PixelMemory memory);
  // An image over `memory` whose pixels are what the memory holds (not
  // cleared): for a buffer that is written whole, such as a compositor's
  // frame. Throws std::invalid_argument when the rect does not fit.
  static PartialImage borrowing(int width, int height, Rect2i rect, PixelMemory memory);
  // A copy owns its pixels; a moved image keeps what it had, borrowed or owned.
  PartialImage(const PartialImage& other);
  PartialImage& operator=(const PartialImage& other);
  PartialImage(PartialImage&& other) noexcept;
  PartialImage& operator=(PartialImage&& other) noexcept;
  static PartialImage full(int width, int height) { return PartialImage(width, height, {0, 0, width, height}); }

  int width() const { return width_; }    // of the whole frame
  int height() const { return height_; }  // of the whole frame
  const Rect2i& rect() const { return rect_; }

  RGBA& at(int x, int y) { return data_[index(x, y)]; }
  const RGBA& at(int x, int y) const { return data_[index(x, y)]; }
  // Any pixel of the frame; transparent outside rect().
  RGBA get(int x, int y) const;

  PixelSpan<RGBA> pixels() { return {data_, size_}; }
  PixelSpan<const RGBA> pixels() const { return {data_, size_}; }
  // The pixels live in memory the image borrows (PixelMemory).
  bool borrowsPixels() const { return size_ > 0 && own_.empty(); }

  // this = this over back (this is in front), over the union of the rects.
  void compositeOver(const PartialImage& back);
  // A copy restricted (or extended, with transparent pixels) to `r`.
  PartialImage cropped(Rect2i r) const;
  // Smallest rect holding every pixel with alpha > 0 (empty if none).
  Rect2i occupiedRect() const;

 private:
  void forget();  // an empty image (what a moved-from one is)
  size_t index(int x, int y) const { return size_t(y - rect_.y0) * rect_.width() + (x - rect_.x0); }
  int width_ = 0, height_ = 0;
  Rect2i rect_;
  std::vector<RGBA> own_;  // empty when the pixels are borrowed
  RGBA* data_ = nullptr;   // own_.data() or borrowed memory
  size_t size_ = 0;        // rect_.area()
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
