#include "worker/compositing/composite_rows.h"

#include <algorithm>
#include <cstring>

#include "worker/compositing/pixel_rows.h"

namespace worker {

using farm::RGBA;

namespace {

// Copies n pixels of `s` from column x of row y to `dst`, decoding float16.
void copyFrom(const Source& s, int x, int y, RGBA* dst, size_t n) {
  const size_t offset = size_t(y - s.rect.y0) * s.stride + size_t(x - s.rect.x0);
  if (s.f32)
    std::memcpy(dst, s.f32 + offset, n * sizeof(RGBA));
  else
    halfRowToFloat(s.f16 + 4 * offset, dst, n);
}

}  // namespace

void compositeRows(std::vector<Source>& sources, const MutablePixelView& out, Scratch& rowScratch) {
  std::sort(sources.begin(), sources.end(), [](const Source& a, const Source& b) { return a.position < b.position; });
  const int x0 = out.rect.x0, x1 = out.rect.x1;
  RGBA* decoded = rowScratch.get<RGBA>(size_t(std::max(out.rect.width(), 1)));
  for (int y = out.rect.y0; y < out.rect.y1; ++y) {
    RGBA* const row = out.row(y);
    const auto o = [&](int x) { return row + (x - x0); };  // pixel of frame column x
    int begin = x1, end = x1;                               // the written span; empty
    for (const Source& s : sources) {
      if (y < s.rect.y0 || y >= s.rect.y1) continue;
      const int a = std::max(s.rect.x0, x0), b = std::min(s.rect.x1, x1);
      if (a >= b) continue;
      if (begin >= end) {
        copyFrom(s, a, y, o(a), size_t(b - a));
        begin = a;
        end = b;
        continue;
      }
      // Behind what is written: "over" where they meet.
      const int m0 = std::max(a, begin), m1 = std::min(b, end);
      if (m0 < m1) {
        const size_t offset = size_t(y - s.rect.y0) * s.stride + size_t(m0 - s.rect.x0);
        const RGBA* src = s.f32 ? s.f32 + offset : decoded;
        if (!s.f32) halfRowToFloat(s.f16 + 4 * offset, decoded, size_t(m1 - m0));
        overRow(o(m0), src, size_t(m1 - m0));
      }
      // Beside it: copies, and cleared gaps between them and the written span.
      if (a < begin) {
        const int c = std::min(b, begin);
        copyFrom(s, a, y, o(a), size_t(c - a));
        clearRow(o(c), size_t(begin - c));
        begin = a;
      }
      if (b > end) {
        const int c = std::max(a, end);
        clearRow(o(end), size_t(c - end));
        copyFrom(s, c, y, o(c), size_t(b - c));
        end = b;
      }
    }
    clearRow(o(x0), size_t(begin - x0));
    clearRow(o(end), size_t(x1 - end));
  }
}

}  // namespace worker
