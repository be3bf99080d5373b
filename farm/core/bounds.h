// Axis-aligned boxes: Bounds3i for voxel and brick index ranges (half-open,
// [lo, hi)), Bounds3f for continuous boxes, Rect2i for screen rectangles.
#pragma once

#include <limits>
#include <string>

#include "farm/core/vec.h"

namespace farm {

struct Bounds3i {
  Vec3i lo, hi;  // half-open: lo <= p < hi
  constexpr Bounds3i() = default;
  constexpr Bounds3i(Vec3i lo_, Vec3i hi_) : lo(lo_), hi(hi_) {}
  constexpr bool empty() const { return hi.x <= lo.x || hi.y <= lo.y || hi.z <= lo.z; }
  constexpr Vec3i extent() const { return empty() ? Vec3i{} : hi - lo; }
  constexpr int64_t volume() const { return extent().volume(); }
  constexpr bool contains(Vec3i p) const {
    return p.x >= lo.x && p.y >= lo.y && p.z >= lo.z && p.x < hi.x && p.y < hi.y && p.z < hi.z;
  }
  constexpr Bounds3i intersect(const Bounds3i& o) const { return {max(lo, o.lo), min(hi, o.hi)}; }
  constexpr Bounds3i grown(int g) const { return {lo - Vec3i{g, g, g}, hi + Vec3i{g, g, g}}; }
  constexpr bool operator==(const Bounds3i& o) const { return lo == o.lo && hi == o.hi; }
  std::string toString() const;
};

struct Bounds3f {
  Vec3f lo, hi;
  constexpr Vec3f extent() const { return hi - lo; }
  constexpr Vec3f center() const { return (lo + hi) * 0.5f; }
  std::string toString() const;
};

// Screen rectangle in pixels, half-open.
struct Rect2i {
  int x0 = 0, y0 = 0, x1 = 0, y1 = 0;
  constexpr bool empty() const { return x1 <= x0 || y1 <= y0; }
  constexpr int width() const { return empty() ? 0 : x1 - x0; }
  constexpr int height() const { return empty() ? 0 : y1 - y0; }
  constexpr int64_t area() const { return int64_t(width()) * height(); }
  constexpr Rect2i intersect(const Rect2i& o) const {
    return {std::max(x0, o.x0), std::max(y0, o.y0), std::min(x1, o.x1), std::min(y1, o.y1)};
  }
  constexpr Rect2i unite(const Rect2i& o) const {
    if (empty()) return o;
    if (o.empty()) return *this;
    return {std::min(x0, o.x0), std::min(y0, o.y0), std::max(x1, o.x1), std::max(y1, o.y1)};
  }
  constexpr bool operator==(const Rect2i& o) const {
    return x0 == o.x0 && y0 == o.y0 && x1 == o.x1 && y1 == o.y1;
  }
  std::string toString() const;
};

}  // namespace farm
