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
// opacity 1 - exp(-depth), and the point values when x_f = x_b. The tables
// are double prefix sums, so spans of zero opacity integrate to exactly zero
// (skipping stays exact) and no digits are lost in the differences. Building
// them is O(4096): a transfer function that changes every frame costs nothing.
// Measured against a 2-D table with self-attenuation (R = 128 and 512):
// the same errors on Marschner-Lobb and Taylor-Green, at no build cost
// (tests/farm/classification_test.cpp, docs/rendering.md).
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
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
  // outside [0, 1] is empty: P and K are constant there).
  Segment segment(float xf, float xb, double voxels) const {
    const At f = at(xf), b = at(xb);
    const double dx = double(xb) - double(xf), dp = b.p - f.p;
    if (std::fabs(dx) < kDegenerate) return point(0.5f * (xf + xb), voxels);
    const double depth = voxels * dp / dx;
    if (!(std::fabs(dp) > 0)) return {0.0, colorAt(0.5f * (xf + xb))};
    return {depth, {float((b.kr - f.kr) / dp), float((b.kg - f.kg) / dp), float((b.kb - f.kb) / dp)}};
  }
  // The limit x_b -> x_f: the entry's extinction and mean colour.
  Segment point(float x, double voxels) const {
    if (!(x >= 0.0f && x <= 1.0f)) return {0.0, {}};
    const double* e = &prefix_[4 * entryOf(x)];
    const double dp = e[4] - e[0];
    if (!(dp > 0)) return {0.0, colorAt(x)};
    return {voxels * dp * double(kEntries - 1),
            {float((e[5] - e[1]) / dp), float((e[6] - e[2]) / dp), float((e[7] - e[3]) / dp)}};
  }

  // The prefix integrals for vector code: (P, Kr, Kg, Kb) of entry i at
  // 4 i, so that entries i and i + 1 are one 64-byte load.
  const double* prefix() const { return prefix_.data(); }

  // Below this |x_b - x_f| a segment counts as constant (far below one entry, 2.4e-4).
  static constexpr double kDegenerate = 1.0 / (1 << 22);

 private:
  struct At {
    double p, kr, kg, kb;
  };
  static size_t entryOf(float x) { return size_t(std::min(int(x * float(kEntries - 1)), kEntries - 2)); }
  At at(float x) const {
    const float c = x > 0 ? (x < 1 ? x : 1) : 0;
    const double f = double(c) * double(kEntries - 1);
    const size_t i = size_t(std::min(int(f), kEntries - 2));
    const double u = f - double(i);
    const double* e = &prefix_[4 * i];
    const auto lerp = [&](int k) { return e[k] + (e[4 + k] - e[k]) * u; };
    return {lerp(0), lerp(1), lerp(2), lerp(3)};
  }
  Color colorAt(float x) const;

  double dt_;
  std::vector<double> prefix_;  // (P, Kr, Kg, Kb) per entry
  std::vector<Color> straight_;
};

}  // namespace farm
