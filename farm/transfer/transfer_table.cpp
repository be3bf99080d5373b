#include "farm/transfer/transfer_table.h"

#include <algorithm>

namespace farm {

TransferTable::TransferTable(const std::function<ColorAlpha(float)>& tf, double dt) : dt_(dt) {
  table_.resize(kEntries);
  straight_.resize(kEntries);
  opaquePrefix_.resize(kEntries);
  voxelAlpha_.resize(kEntries);
  int count = 0;
  for (int i = 0; i < kEntries; ++i) {
    const ColorAlpha ca = tf(float(i) / float(kEntries - 1));
    float a = ca.alpha >= kOpacityFloor ? std::min(ca.alpha, 1.0f) : 0.0f;
    if (!(a >= 0)) a = 0;  // NaN from a user function
    voxelAlpha_[size_t(i)] = a;
    // Rounded to a float value: no accuracy lost that matters (relative 6e-8;
    // the ray's transmittance is in double), and vector code loads entries i and
    // i + 1 as one 64-bit pair of floats (packet_tables.h).
    const double ad = double(float(correctOpacity(a, dt)));
    const Color c{clamp01(ca.color.r), clamp01(ca.color.g), clamp01(ca.color.b)};
    straight_[size_t(i)] = c;
    table_[size_t(i)] = {float(c.r * ad), float(c.g * ad), float(c.b * ad), ad};
    count += ad > 0 ? 1 : 0;
    opaquePrefix_[size_t(i)] = count;
  }
}

Color TransferTable::color(float x) const {
  x = x > 0 ? (x < 1 ? x : 1) : 0;
  const float f = x * float(kEntries - 1);
  int i = std::min(int(f), kEntries - 2);
  return lerp(straight_[size_t(i)], straight_[size_t(i) + 1], f - float(i));
}

bool TransferTable::transparentOver(float x0, float x1) const {
  if (table_.empty()) return true;
  if (x1 < -kRangeSlack || x0 > 1 + kRangeSlack) return true;  // all empty space
  // Interpolation between entries reaches one entry beyond each end.
  auto idx = [](float x) { return int(std::clamp(x, 0.0f, 1.0f) * float(kEntries - 1)); };
  const int lo = std::max(idx(x0), 0);
  const int hi = std::min(idx(x1) + 1, kEntries - 1);
  const int before = lo > 0 ? opaquePrefix_[size_t(lo - 1)] : 0;
  return opaquePrefix_[size_t(hi)] - before == 0;
}

}  // namespace farm
