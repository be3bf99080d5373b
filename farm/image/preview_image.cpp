#include "farm/image/preview_image.h"

#include <algorithm>
#include <stdexcept>
#include <vector>

namespace farm {

namespace {

// Source span [lo, hi) of output pixel i, in source pixels with weights at the ends.
struct Span {
  int first, last;           // source pixels touched
  double firstWeight, lastWeight;
};

std::vector<Span> spans(int from, int to) {
  std::vector<Span> out(static_cast<size_t>(to));
  const double scale = double(from) / to;
  for (int i = 0; i < to; ++i) {
    const double lo = i * scale, hi = (i + 1) * scale;
    Span s;
    s.first = int(lo);
    s.last = std::min(from - 1, int(hi - 1e-9));
    s.firstWeight = (s.first == s.last ? hi - lo : s.first + 1 - lo);
    s.lastWeight = (s.first == s.last ? 0 : hi - s.last);
    out[size_t(i)] = s;
  }
  return out;
}

double weightOf(const Span& s, int p) {
  if (p == s.first) return s.firstWeight;
  if (p == s.last) return s.lastWeight;
  return 1.0;
}

}  // namespace

ImageRGB8 previewOf(const ImageRGB8& frame, int maxWidth) {
  if (maxWidth < 1) throw std::invalid_argument("previewOf: maxWidth must be at least 1");
  if (frame.width <= maxWidth) return frame;
  ImageRGB8 out;
  out.width = maxWidth;
  out.height = std::max(1, int((int64_t(frame.height) * maxWidth + frame.width / 2) / frame.width));
  out.rgb.assign(size_t(out.width) * out.height * 3, 0);
  const std::vector<Span> xs = spans(frame.width, out.width), ys = spans(frame.height, out.height);
  std::vector<double> row(size_t(out.width) * 3);
  for (int oy = 0; oy < out.height; ++oy) {
    std::fill(row.begin(), row.end(), 0.0);
    const Span& sy = ys[size_t(oy)];
    double area = 0;
    for (int y = sy.first; y <= sy.last; ++y) {
      const double wy = weightOf(sy, y);
      if (wy <= 0) continue;
      const uint8_t* src = &frame.rgb[size_t(y) * frame.width * 3];
      for (int ox = 0; ox < out.width; ++ox) {
        const Span& sx = xs[size_t(ox)];
        double r = 0, g = 0, b = 0;
        for (int x = sx.first; x <= sx.last; ++x) {
          const double wx = weightOf(sx, x);
          r += wx * src[x * 3], g += wx * src[x * 3 + 1], b += wx * src[x * 3 + 2];
        }
        row[size_t(ox) * 3] += wy * r, row[size_t(ox) * 3 + 1] += wy * g, row[size_t(ox) * 3 + 2] += wy * b;
      }
      area += wy;
    }
    for (int ox = 0; ox < out.width; ++ox) {
      const Span& sx = xs[size_t(ox)];
      double wx = 0;
      for (int x = sx.first; x <= sx.last; ++x) wx += weightOf(sx, x);
      for (int c = 0; c < 3; ++c)
        out.rgb[(size_t(oy) * out.width + ox) * 3 + c] = uint8_t(std::clamp(row[size_t(ox) * 3 + c] / (area * wx) + 0.5, 0.0, 255.0));
    }
  }
  return out;
}

}  // namespace farm
