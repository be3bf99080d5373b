#include "farm/transfer/preintegrated_table.h"

#include "farm/transfer/transfer_table.h"

namespace farm {

namespace {
// Opacity 1 would be infinite extinction: one part in 2^24 short of it.
constexpr double kMaxVoxelAlpha = 1.0 - 1.0 / (1 << 24);
double extinction(double alpha) { return -std::log1p(-std::min(alpha, kMaxVoxelAlpha)); }
}  // namespace

PreIntegratedTable::PreIntegratedTable(const TransferTable& tf) : dt_(tf.step()) {
  constexpr int n = kEntries;
  prefix_.assign(4 * size_t(n), 0.0);
  straight_.resize(n);
  for (int i = 0; i < n; ++i) straight_[size_t(i)] = tf.straight(i);
  // Entry i spans [x_i, x_i+1]: its mean extinction and colour-weighted
  // extinction from the trapezoid of its two ends (0 when both ends are 0).
  const double h = 1.0 / double(n - 1);
  for (int i = 0; i + 1 < n; ++i) {
    const double t0 = extinction(tf.voxelAlpha(i)), t1 = extinction(tf.voxelAlpha(i + 1));
    const Color& c0 = straight_[size_t(i)];
    const Color& c1 = straight_[size_t(i) + 1];
    const double* e = &prefix_[4 * size_t(i)];
    double* next = &prefix_[4 * size_t(i) + 4];
    next[0] = e[0] + 0.5 * (t0 + t1) * h;
    next[1] = e[1] + 0.5 * (t0 * c0.r + t1 * c1.r) * h;
    next[2] = e[2] + 0.5 * (t0 * c0.g + t1 * c1.g) * h;
    next[3] = e[3] + 0.5 * (t0 * c0.b + t1 * c1.b) * h;
  }
}

Color PreIntegratedTable::colorAt(float x) const {
  const float c = x > 0 ? (x < 1 ? x : 1) : 0;
  const float f = c * float(kEntries - 1);
  const size_t i = size_t(std::min(int(f), kEntries - 2));
  return lerp(straight_[i], straight_[i + 1], f - float(i));
}

}  // namespace farm
