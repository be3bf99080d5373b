#include "farm/overlay/overlay_canvas.h"

#include <stdexcept>

namespace farm {

OverlayCanvas::OverlayCanvas(PartialImage& frame) : frame_(frame), w_(frame.width()), h_(frame.height()) {
  if (!(frame.rect() == Rect2i{0, 0, w_, h_})) throw std::invalid_argument("overlays paint on a whole frame");
  touched_.assign(size_t(w_) * h_, 0);
}

void OverlayCanvas::blend(int x, int y, Color c, float a) {
  if (x < 0 || y < 0 || x >= w_ || y >= h_ || !(a > 0)) return;
  a = std::min(a, 1.0f);
  RGBA& p = frame_.at(x, y);
  const float t = 1 - a;
  p = {c.r * a + p.r * t, c.g * a + p.g * t, c.b * a + p.b * t, a + p.a * t};
  uint8_t& m = touched_[size_t(y) * w_ + x];
  if (!m) m = 1, ++painted_;
}

void OverlayCanvas::fill(const Rect2i& r, Color c, float a) {
  const Rect2i q = r.intersect({0, 0, w_, h_});
  for (int y = q.y0; y < q.y1; ++y)
    for (int x = q.x0; x < q.x1; ++x) blend(x, y, c, a);
}

void OverlayCanvas::text(const TextBitmap& b, int x, int y, Color c, float a) {
  for (int j = 0; j < b.height; ++j)
    for (int i = 0; i < b.width; ++i)
      if (const uint8_t cov = b.at(i, j)) blend(x + i, y + j, c, a * float(cov) / 255.0f);
}

}  // namespace farm
