#include "farm/image/image.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace farm {

PartialImage::PartialImage(int width, int height, Rect2i rect) : PartialImage(width, height, rect, PixelMemory{}) {}

PartialImage::PartialImage(int width, int height, Rect2i rect, PixelMemory memory)
    : width_(width), height_(height), rect_(rect.intersect({0, 0, width, height})), size_(size_t(rect_.area())) {
  if (size_ > 0 && size_ <= memory.capacity) {
    data_ = memory.data;
    std::fill_n(data_, size_, RGBA{});
  } else {
    own_.assign(size_, RGBA{});
    data_ = own_.data();
  }
}

PartialImage PartialImage::borrowing(int width, int height, Rect2i rect, PixelMemory memory) {
  PartialImage img;
  img.width_ = width;
  img.height_ = height;
  img.rect_ = rect.intersect({0, 0, width, height});
  img.size_ = size_t(img.rect_.area());
  if (img.size_ > memory.capacity || (img.size_ > 0 && !memory.data))
    throw std::invalid_argument("PartialImage::borrowing: the memory holds fewer pixels than the rect");
  img.data_ = memory.data;
  return img;
}

PartialImage::PartialImage(const PartialImage& o)
    : width_(o.width_), height_(o.height_), rect_(o.rect_), own_(o.data_, o.data_ + o.size_), data_(own_.data()),
      size_(o.size_) {}

PartialImage& PartialImage::operator=(const PartialImage& o) {
  if (this != &o) *this = PartialImage(o);
  return *this;
}

PartialImage::PartialImage(PartialImage&& o) noexcept
    : width_(o.width_), height_(o.height_), rect_(o.rect_), own_(std::move(o.own_)), data_(o.data_), size_(o.size_) {
  o.forget();
}

PartialImage& PartialImage::operator=(PartialImage&& o) noexcept {
  if (this == &o) return *this;
  width_ = o.width_;
  height_ = o.height_;
  rect_ = o.rect_;
  own_ = std::move(o.own_);  // the buffer moves with its pointer
  data_ = o.data_;
  size_ = o.size_;
  o.forget();
  return *this;
}

void PartialImage::forget() {
  width_ = height_ = 0;
  rect_ = {};
  own_.clear();
  data_ = nullptr;
  size_ = 0;
}

RGBA PartialImage::get(int x, int y) const {
  if (x < rect_.x0 || y < rect_.y0 || x >= rect_.x1 || y >= rect_.y1) return {};
  return at(x, y);
}

PartialImage PartialImage::cropped(Rect2i r) const {
  PartialImage out(width_, height_, r);
  const Rect2i common = out.rect().intersect(rect_);
  for (int y = common.y0; y < common.y1; ++y)
    for (int x = common.x0; x < common.x1; ++x) out.at(x, y) = at(x, y);
  return out;
}

void PartialImage::compositeOver(const PartialImage& back) {
  const Rect2i u = rect_.unite(back.rect());
  if (!(u == rect_)) *this = cropped(u);
  const Rect2i common = rect_.intersect(back.rect());
  for (int y = common.y0; y < common.y1; ++y)
    for (int x = common.x0; x < common.x1; ++x) at(x, y) = over(at(x, y), back.at(x, y));
}

Rect2i PartialImage::occupiedRect() const {
  Rect2i r{rect_.x1, rect_.y1, rect_.x0, rect_.y0};
  bool any = false;
  for (int y = rect_.y0; y < rect_.y1; ++y)
    for (int x = rect_.x0; x < rect_.x1; ++x)
      if (at(x, y).a > 0) {
        any = true;
        r.x0 = std::min(r.x0, x);
        r.y0 = std::min(r.y0, y);
        r.x1 = std::max(r.x1, x + 1);
        r.y1 = std::max(r.y1, y + 1);
      }
  return any ? r : Rect2i{};
}

ImageRGB8 toRGB8(const PartialImage& img, Color bg) {
  ImageRGB8 out;
  out.width = img.width();
  out.height = img.height();
  out.rgb.resize(size_t(out.width) * out.height * 3);
  auto q = [](float v) { return uint8_t(std::lround(clamp01(v) * 255.0f)); };
  for (int y = 0; y < out.height; ++y)
    for (int x = 0; x < out.width; ++x) {
      const RGBA p = img.get(x, y);
      const float t = 1.0f - p.a;
      uint8_t* o = &out.rgb[(size_t(y) * out.width + x) * 3];
      o[0] = q(p.r + t * bg.r);
      o[1] = q(p.g + t * bg.g);
      o[2] = q(p.b + t * bg.b);
    }
  return out;
}

float maxAbsDifference(const PartialImage& a, const PartialImage& b) {
  float m = 0;
  for (int y = 0; y < std::max(a.height(), b.height()); ++y)
    for (int x = 0; x < std::max(a.width(), b.width()); ++x) {
      const RGBA p = a.get(x, y), q = b.get(x, y);
      m = std::max({m, std::fabs(p.r - q.r), std::fabs(p.g - q.g), std::fabs(p.b - q.b), std::fabs(p.a - q.a)});
    }
  return m;
}

}  // namespace farm
