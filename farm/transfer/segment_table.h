// Engel, Kraus and Ertl's (2001) original pre-integration table for one
// fixed step: entry (f, b) is the whole segment from value f / (R - 1) at its
// front to b / (R - 1) at its back (PreIntegratedTable::segment, exactly),
// as premultiplied colour and opacity; a piece reads it by bilinear
// interpolation in (front, back): four entries and no arithmetic beyond the
// blend, where the prefix table takes two rows per end, a division and an
// exponential. The price is the blend's error near sharp transfer functions
// and R^2 entries per transfer function (docs/benchmarks.md, "Pre-integration").
// Not in the marcher: measured there and taken out (docs/rendering.md,
// "Pre-integration"); bench_preintegration builds and times it.
#pragma once

#include <cstddef>
#include <vector>

namespace farm {

class PreIntegratedTable;

class SegmentTable {
 public:
  static constexpr int kResolution = 512;
  explicit SegmentTable(const PreIntegratedTable& pre, int resolution = kResolution);

  // Plane c (0-2: premultiplied r, g, b; 3: opacity) of R x R floats, entry
  // (f, b) at f R + b.
  const float* plane(int c) const { return planes_.data() + size_t(c) * size_t(r_) * size_t(r_); }
  size_t bytes() const { return planes_.size() * sizeof(float); }

  // Where a normalised value falls on an axis: entry i (in [0, R - 2]) and
  // the weight u of i + 1 (values outside [0, 1] clamp to its ends).
  void axis(float x, int& i, float& u) const {
    const float c = (x > 0 ? (x < 1 ? x : 1.0f) : 0.0f) * float(r_ - 1);  // NaN -> 0
    i = int(c) < r_ - 2 ? int(c) : r_ - 2;
    u = c - float(i);
  }
  // The bilinear lookup of the segment from xf to xb: (r, g, b, opacity).
  void lookup(float xf, float xb, float out[4]) const {
    int i, j;
    float u, v;
    axis(xf, i, u), axis(xb, j, v);
    const size_t e = size_t(i) * size_t(r_) + size_t(j);
    for (int c = 0; c < 4; ++c) {
      const float* p = plane(c) + e;
      const float lo = p[0] + (p[1] - p[0]) * v, hi = p[r_] + (p[r_ + 1] - p[r_]) * v;
      out[c] = lo + (hi - lo) * u;
    }
  }

 private:
  int r_;
  std::vector<float> planes_;
};

}  // namespace farm
