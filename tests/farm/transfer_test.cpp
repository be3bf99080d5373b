// Transfer functions: the Gaussian sum is clamped, colours interpolate between
// curve centres, and the recolour formula never divides by zero.
#include <gtest/gtest.h>

#include <cmath>

#include "farm/transfer/transfer_function.h"
#include "farm/transfer/transfer_table.h"

using namespace farm;

TEST(GaussianTransfer, SumIsClampedToOne) {
  const GaussianTransfer tf(6, 0.3f, std::vector<Color>(6, Color{1, 1, 1}), std::vector<float>(6, 1.0f));
  float unclampedMax = 0;
  for (int i = 0; i <= 100; ++i) {
    const float x = i / 100.0f;
    EXPECT_LE(tf.opacity(x), 1.0f);
    EXPECT_GE(tf.opacity(x), 0.0f);
    float sum = 0;
    for (int c = 0; c < 6; ++c) {
      const float d = x - GaussianTransfer::center(c, 6);
      sum += std::exp(-d * d / (2 * 0.3f * 0.3f));
    }
    unclampedMax = std::max(unclampedMax, sum);
  }
  EXPECT_GT(unclampedMax, 2.0f) << "the test must exercise the clamp";
  EXPECT_EQ(tf.opacity(0.5f), 1.0f);
}

TEST(GaussianTransfer, CurvesPeakAtTheirCentresWithTheirOpacity) {
  const std::vector<float> alphas = {0.1f, 0.2f, 0.3f, 0.4f, 0.5f, 0.6f};
  const GaussianTransfer tf(6, 0.01f, std::vector<Color>(6, Color{1, 1, 1}), alphas);
  for (int i = 0; i < 6; ++i) EXPECT_NEAR(tf.opacity(float(i + 1) / 7.0f), alphas[size_t(i)], 1e-4);
  const GaussianTransfer single = GaussianTransfer::singleCurve(6, 0.04f, 2);
  EXPECT_NEAR(single.opacity(3.0f / 7.0f), 1.0f, 1e-6);
  EXPECT_LT(single.opacity(2.0f / 7.0f), 0.01f);
}

TEST(GaussianTransfer, ColourIsLinearBetweenCurveCentres) {
  const std::vector<Color> colors = {{1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
  const GaussianTransfer tf(3, 0.04f, colors, {1, 1, 1});
  const Color mid = tf.color(0.375f);  // halfway between 1/4 and 2/4
  EXPECT_NEAR(mid.r, 0.5f, 1e-5);
  EXPECT_NEAR(mid.g, 0.5f, 1e-5);
  EXPECT_NEAR(tf.color(0.0f).r, 1.0f, 1e-6);
  EXPECT_NEAR(tf.color(1.0f).b, 1.0f, 1e-6);
}

TEST(PiecewiseTransfer, InterpolatesBetweenSortedPoints) {
  const PiecewiseTransfer tf({{0.8f, {0, 0, 1}, 1.0f}, {0.2f, {1, 0, 0}, 0.0f}});
  EXPECT_NEAR(tf(0.5f).alpha, 0.5f, 1e-6);
  EXPECT_NEAR(tf(0.5f).color.r, 0.5f, 1e-6);
  EXPECT_EQ(tf(0.0f).alpha, 0.0f);
  EXPECT_EQ(tf(1.0f).alpha, 1.0f);
}

TEST(TransferTable, TransparentRangesAreExactlyThoseOfZeroOpacity) {
  const PiecewiseTransfer tf({{0.0f, {1, 1, 1}, 0.0f}, {0.5f, {1, 1, 1}, 0.0f}, {0.6f, {1, 1, 1}, 1.0f}});
  const TransferTable t([&](float x) { return tf(x); }, 0.5);
  EXPECT_TRUE(t.transparentOver(0.0f, 0.45f));
  EXPECT_FALSE(t.transparentOver(0.0f, 0.55f));
  EXPECT_FALSE(t.transparentOver(0.7f, 0.8f));
  // NaN and values outside [0, 1] are empty space, never an index out of the table.
  EXPECT_EQ(t.lookup(std::nanf("")).alpha, 0.0);
  EXPECT_EQ(t.lookup(7.0f).alpha, 0.0);
  EXPECT_EQ(t.lookup(-0.01f).alpha, 0.0);
  EXPECT_TRUE(t.transparentOver(1.5f, 7.0f));
  EXPECT_TRUE(t.transparentOver(-3.0f, -0.5f));
  EXPECT_FALSE(t.transparentOver(-3.0f, 0.7f));
  // Within the rounding slack a value is clamped, not dropped.
  EXPECT_EQ(t.lookup(1.0f + TransferTable::kRangeSlack / 2).alpha, t.lookup(1.0f).alpha);
  EXPECT_GT(t.lookup(1.0f).alpha, 0.0);
}
