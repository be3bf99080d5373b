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
  inc_.assign(4 * size_t(n), 0.0);
  prefix_.assign(4 * size_t(n), 0.0);
  rows_.assign(size_t(kRowFloats) * size_t(n), 0.0f);
  // Entry i spans [x_i, x_i+1]: its mean extinction and colour-weighted
  // extinction from the trapezoid of its two ends (0 when both ends are 0),
  // rounded to float, so that the float rows hold them exactly; the prefix
  // sums add those values in double.
  const double h = 1.0 / double(n - 1);
  for (int i = 0; i + 1 < n; ++i) {
    const double t0 = extinction(tf.voxelAlpha(i)), t1 = extinction(tf.voxelAlpha(i + 1));
    const Color& c0 = tf.straight(i);
    const Color& c1 = tf.straight(i + 1);
    double* e = &inc_[4 * size_t(i)];
    e[0] = float(0.5 * (t0 + t1) * h);
    e[1] = float(0.5 * (t0 * c0.r + t1 * c1.r) * h);
    e[2] = float(0.5 * (t0 * c0.g + t1 * c1.g) * h);
    e[3] = float(0.5 * (t0 * c0.b + t1 * c1.b) * h);
    for (int c = 0; c < 4; ++c) prefix_[4 * size_t(i + 1) + c] = prefix_[4 * size_t(i) + c] + e[c];
  }
  for (int i = 0; i < n; ++i) {
    float* row = &rows_[size_t(kRowFloats) * size_t(i)];
    for (int c = 0; c < 4; ++c) {
      const double p = prefix_[4 * size_t(i) + c];
      row[kHigh + c] = float(p);
      row[kLow + c] = float(p - double(float(p)));
      row[kInc + c] = float(inc_[4 * size_t(i) + c]);
    }
  }
}

}  // namespace farm
