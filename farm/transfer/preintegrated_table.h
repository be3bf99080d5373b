// Pre-integrated classification (Engel, Kraus, Ertl 2001): the opacity and
// colour of a whole ray segment whose value runs linearly from x_f (front) to
// x_b (back), instead of the transfer function at one point. Sharp transfer
// functions then cost no extra samples: a thin opacity peak that falls
// between two samples is still integrated.
//
// With the extinction per voxel tau(x) = -ln(1 - alpha(x)), constant within
// each of the transfer table's 4096 entries (the entry's mean), its integral
// P(x) = int_0^x tau and K(x) = int_0^x tau c (c the straight colour), both
// exactly piecewise linear, a segment of L voxels has
//   optical depth  L (P(x_b) - P(x_f)) / (x_b - x_f)    (exact),
//   mean colour    (K(x_b) - K(x_f)) / (P(x_b) - P(x_f)) (Engel's: without
//                                                          self-attenuation),
// opacity 1 - exp(-depth), and the point values when x_f = x_b. Building the
// table is O(4096): a transfer function that changes every frame costs nothing.
// Measured against a 2-D table with self-attenuation (R = 128 and 512):
// the same errors on Marschner-Lobb and Taylor-Green, at no build cost
// (tests/farm/classification_test.cpp, docs/rendering.md).
//
// How a segment is evaluated (segment(), and the vector code in float, from
// rows()): with f = x (kEntries - 1), its ends lo <= hi fall in entries i_lo,
// i_hi at fractions u_lo, u_hi. In one entry the integrand is constant, so
// the depth is the entry's own slope L (kEntries - 1) inc(i) and the colour
// its mean, with no difference taken at all; across entries
//   P(hi) - P(lo) = [P(i_hi) - P(i_lo + 1)] + (1 - u_lo) inc(i_lo) + u_hi inc(i_hi),
// a sum of non-negative terms over the length
//   (i_hi - i_lo - 1) + (1 - u_lo) + u_hi,
// so the ratio stays a mean of the entries' slopes however short the
// segment. Only the whole entries' part is a difference of prefix sums: the
// vector code takes it from a float pair (high, low) per prefix, which keeps
// the digits a float prefix would lose where P is large and the segment's
// share small. Spans of zero opacity integrate to exactly zero (skipping
// stays exact). Values outside [0, 1] add length but no depth.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <new>
#include <vector>

#include "farm/core/vec.h"

namespace farm {

class TransferTable;

class PreIntegratedTable {
 public:
  static constexpr int kEntries = 4096;  // TransferTable::kEntries

  explicit PreIntegratedTable(const TransferTable& tf);

  double step() const { return dt_; }

  struct Segment {
    double depth;  // optical depth
    Color color;   // mean straight colour
  };
  // The segment of `voxels` length from x_f to x_b (normalised values;
  // outside [0, 1] is empty: P and K are constant there; NaN: an empty segment).
  Segment segment(float xf, float xb, double voxels) const {
    if (xf != xf || xb != xb) return {0.0, {}};
    const float rawLo = std::min(xf, xb), rawHi = std::max(xf, xb);
    const At lo = at(rawLo), hi = at(rawHi);
    // The length outside [0, 1], in entries.
    const double extra = double(kEntries - 1) * ((rawLo < 0 ? -double(rawLo) : 0.0) + (rawHi > 1 ? double(rawHi) - 1 : 0.0));
    const double* il = &inc_[4 * lo.i];
    double num[4], den;
    if (lo.i == hi.i && extra == 0) {
      for (int c = 0; c < 4; ++c) num[c] = il[c];
      den = 1;
    } else if (lo.i == hi.i) {
      const double s = hi.u - lo.u;
      for (int c = 0; c < 4; ++c) num[c] = s * il[c];
      den = s + extra;
    } else {
      const double* ih = &inc_[4 * hi.i];
      const double* ph = &prefix_[4 * hi.i];
      const double* pl = &prefix_[4 * (lo.i + 1)];
      for (int c = 0; c < 4; ++c) num[c] = (ph[c] - pl[c]) + (1 - lo.u) * il[c] + hi.u * ih[c];
      den = double(hi.i - lo.i - 1) + (1 - lo.u) + hi.u + extra;
    }
    if (!(num[0] > 0)) return {0.0, {}};
    return {voxels * double(kEntries - 1) * num[0] / den,
            {float(num[1] / num[0]), float(num[2] / num[0]), float(num[3] / num[0])}};
  }
  // The limit x_b -> x_f: the entry's extinction and mean colour.
  Segment point(float x, double voxels) const { return segment(x, x, voxels); }

  // For vector code: entry i's row of kRowFloats floats at kRowFloats i,
  // 64-byte aligned: the prefix sums (P, Kr, Kg, Kb) at the entry's start as
  // float pairs, high parts at kHigh, low parts at kLow (prefix = high +
  // low), and the entry's own increments (P, Kr, Kg, Kb) at kInc.
  static constexpr int kRowFloats = 16, kHigh = 0, kLow = 4, kInc = 8;
  const float* rows() const { return rows_.data(); }

 private:
  struct At {
    size_t i;
    double u;
  };
  // Entry and fraction of a value, clamped to [0, 1].
  static At at(float x) {
    const float c = x > 0 ? (x < 1 ? x : 1) : 0;
    const double f = double(c) * double(kEntries - 1);
    const size_t i = size_t(std::min(int(f), kEntries - 2));
    return {i, f - double(i)};
  }

  template <class T>
  struct Aligned64 {
    using value_type = T;
    Aligned64() = default;
    template <class U>
    Aligned64(const Aligned64<U>&) {}
    T* allocate(size_t n) { return static_cast<T*>(::operator new(n * sizeof(T), std::align_val_t(64))); }
    void deallocate(T* p, size_t) { ::operator delete(p, std::align_val_t(64)); }
    bool operator==(const Aligned64&) const { return true; }
    bool operator!=(const Aligned64&) const { return false; }
  };

  double dt_;
  std::vector<double> inc_;     // (P, Kr, Kg, Kb) increments per entry (float values)
  std::vector<double> prefix_;  // their prefix sums, (P, Kr, Kg, Kb) at each entry's start
  std::vector<float, Aligned64<float>> rows_;
};

}  // namespace farm
